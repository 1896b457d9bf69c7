#include "InteractionLoop.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "ContactTable.hpp"
#include "Ip2_HealMat_HealMat_HealPhys.hpp"
#include "Law2_ScGeom_HealPhys_Luding.hpp"
#include "LudingLanes.hpp"
#include "NetworkBound.hpp"
#include "ScGeom.hpp"
#include "../core/FieldState.hpp"
#include "../core/TimeStep.hpp"

namespace healdem {

namespace {

// The history of wall contact slot k as the law sees it.
HEALDEM_INLINE HealHistory loadHistory(const std::vector<Real>& dm, const std::vector<Vector3r>& xi, std::size_t k,
                               bool tangential) {
    HealHistory h;
    h.deltaMax = dm[k];
    if (tangential) h.xi = xi[k];
    return h;
}
HEALDEM_INLINE void storeHistory(std::vector<Real>& dm, std::vector<Vector3r>& xi, std::size_t k, bool tangential,
                         const HealHistory& h) {
    dm[k] = h.deltaMax;
    if (tangential) xi[k] = h.xi;
}

// Raw views of everything the pair loop reads and writes. The loop works through these locals,
// not through the containers: Eigen's vector stores may alias any memory, which would otherwise
// make the compiler reload every container's data pointer after each force it adds. For the same
// reason each loop takes a copy of its own, not a reference: through a reference it reloaded the
// view's pointers at every pair (4 % of a batched step, benchmarks/log.md 2026-12-22 (h)).
struct PairView {
    const Pair* pairs;
    const Vector3r *pos, *vel, *angVel, *shift;  // shift: null unless periodic
    const Real *radius, *kc, *deltaStar, *slope;
    const std::int32_t* material;
    Vector3r *force, *torque, *xi;  // xi: null without tangential history
    Real* deltaMax;
    NormalSnapshot* snapshot;       // null unless an engine asked for the law's values (healing)
    ContactStep* steps;             // null unless an EnergyTracker asked for them
    const HealPhys* unitPhys;       // per material pair (Ip2 with a12 = 1)
    const HealPhys* onlyPhys;       // every particle of one material: its pair's (else null)
    std::size_t nMat;
    Real dt;
};

// r_ij = r_i - r_j of candidate pair k, i at xi and j at xj (with its periodic image shift, if
// any); true if touching.
HEALDEM_INLINE bool pairTouches(const PairView& v, std::size_t k, const Vector3r& xi, const Vector3r& xj,
                                Vector3r& rij) {
    const Pair& pr = v.pairs[k];
    rij = xi - xj;
    if (v.shift) rij += v.shift[k];
    const Real sumR = v.radius[pr.i] + v.radius[pr.j];
    return rij.squaredNorm() < sumR * sumR;
}

// pairTouches for the batched loops, in components (the same operations; as a Vector3r, r_ij went
// through the stack on its way into the lanes), and false also for coincident centres (no normal).
// Not one function for both: built on this one, pairTouches made the one-at-a-time loops 4-16 %
// slower (benchmarks/log.md 2026-12-22 (k)).
HEALDEM_INLINE bool laneTouches(const PairView& v, std::size_t k, const Vector3r& xi, const Vector3r& xj, Real& rx,
                                Real& ry, Real& rz) {
    const Pair& pr = v.pairs[k];
    rx = xi[0] - xj[0], ry = xi[1] - xj[1], rz = xi[2] - xj[2];
    if (v.shift) rx += v.shift[k][0], ry += v.shift[k][1], rz += v.shift[k][2];
    const Real sumR = v.radius[pr.i] + v.radius[pr.j];
    const Real d2 = rx * rx + ry * ry + rz * rz;  // Eigen's squaredNorm: (x² + y²) + z²
    return d2 < sumR * sumR && d2 > 0;
}

// A pair that does not touch has no force and no history (MODEL.md normal step 6); most
// candidates are already clear, so write only when there is something to drop.
HEALDEM_INLINE void dropHistory(const PairView& v, std::size_t k) {
    if (v.snapshot) v.snapshot[k] = NormalSnapshot{0, 0, 0};
    if (v.steps) v.steps[k].touching = false;
    if (v.deltaMax[k] != 0) {
        v.deltaMax[k] = 0;
        if (v.xi) v.xi[k].setZero();
    }
}

// The energy balance's record of one evaluation of the law (ContactStep), `before` the δmax it
// started from. Plastic dissipation: the growth of δmax along the virgin line k1 δ costs
// g(δmax) = k1 δmax²/2 - E(δmax, δmax), the work put in less what the un/reloading line returns
// (exact for any step that crosses δmax or δ*); lowering δmax on the adhesive branch leaves E at
// fixed δ unchanged (both lines pass through (δ, -k'c δ)), so it dissipates nothing. Sliding: the
// spring's energy drop from ξ_trial to ξ, by the trapezoid the leapfrog's work makes of it,
// kt/2 (ξ_trial - ξ)·(ξ_trial - v_t Δt + ξ) (doc/energy.md).
template <class Fx>
HEALDEM_INLINE ContactStep contactStep(std::int32_t i, std::int32_t j, const ScGeom& g, const HealPhys& p, Real kc,
                                       Real before, const HealHistory& h, const LudingForce& f, bool spring, Real dt) {
    ContactStep r;
    r.touching = true;
    r.i = i, r.j = j;
    r.normal = g.normal, r.armI = g.armI, r.armJ = g.armJ, r.deltaDot = g.deltaDot;
    r.vt = Fx::friction ? g.vt : Vector3r::Zero();
    r.delta = g.delta, r.deltaMax = h.deltaMax, r.kc = kc, r.k1 = p.k1, r.slope = p.plasticSlope;
    r.fHys = f.fHys;
    r.fDashpot = Fx::normalViscosity ? p.gamma_n * g.deltaDot : Real(0);
    r.stored = storedNormalEnergy(g.delta, h.deltaMax, p, kc);
    auto lost = [&](Real d) { return p.k1 * d * d / 2 - storedNormalEnergy(d, d, p, kc); };
    r.plastic = h.deltaMax > before ? lost(h.deltaMax) - lost(before) : Real(0);
    const bool tangential = Fx::friction && spring;
    r.kt = tangential ? p.kt : Real(0);
    r.gammaT = Fx::tangentialViscosity ? p.gamma_t : Real(0);
    r.xi = tangential ? h.xi : Vector3r::Zero();
    r.slip = tangential && f.slip ? p.kt / 2 * (f.xiTrial - h.xi).dot(f.xiTrial - g.vt * dt + h.xi) : Real(0);
    return r;
}

// The energy of the tangential spring ξ a contact held, which the law drops with the history at
// the step it opens: kt |ξ|²/2 + kt ξ·v_t Δt/2, the half-step energy the EnergyTracker held for it
// (v_t from the relative surface velocity vij of the half-step velocities, along n).
HEALDEM_INLINE Real releasedSpring(const Vector3r& xi, Real kt, const Vector3r& n, const Vector3r& vij, Real dt) {
    const Vector3r vt = vij - n.dot(vij) * n;
    return kt / 2 * xi.dot(xi + vt * dt);
}

// Force on i and torques on i and j of candidate pair k, i at xi moving with vi, wi and j at xj
// moving with vj, wj (from the particle arrays, or from the halo for the other thread's side of a
// cross pair); its history updated; false if it does not touch (or its centres coincide: no
// normal; unreachable after validation, which refuses overlaps beyond δ*). `phys` holds the
// material pair's Ip2 mix, copied only when the material pair differs from the previous pair's
// (`last`).
template <class Fx>
HEALDEM_INLINE bool pairForce(const PairView& v, std::size_t k, const Vector3r& xi, const Vector3r& vi,
                              const Vector3r& wi, const Vector3r& xj, const Vector3r& vj, const Vector3r& wj,
                              HealPhys& phys, std::size_t& last, Vector3r& f, Vector3r& ti, Vector3r& tj) {
    Vector3r rij;
    ScGeom g{};
    const Pair& pr = v.pairs[k];
    constexpr bool velocity = Fx::normalViscosity || Fx::friction;
    if (!pairTouches(v, k, xi, xj, rij) ||
        !Ig2_Sphere_Sphere_ScGeom::go<velocity, Fx::friction>(rij, v.radius[pr.i], v.radius[pr.j], vi, vj, wi, wj,
                                                              g)) {
        if (Fx::friction && v.steps && v.xi && v.deltaMax[k] != 0 && rij.squaredNorm() > 0) {  // it opened now
            const Vector3r n = rij / rij.norm();
            const Vector3r vij = vi - vj + cross(n, v.radius[pr.i] * wi + v.radius[pr.j] * wj);
            v.steps[k].released =
                releasedSpring(v.xi[k], v.unitPhys[v.material[pr.i] * v.nMat + v.material[pr.j]].kt, n, vij, v.dt);
        }
        dropHistory(v, k);
        return false;
    }
    const std::size_t m = v.material[pr.i] * v.nMat + v.material[pr.j];
    if (m != last) {
        phys = v.unitPhys[m];
        last = m;
    }
    phys.deltaStar = v.deltaStar[k];
    phys.plasticSlope = v.slope[k];
    HealHistory h;
    h.deltaMax = v.deltaMax[k];
    if (Fx::friction && v.xi) h.xi = v.xi[k];
    const Real kc = Fx::adhesion ? contactKc(v.kc[pr.i], v.kc[pr.j]) : Real(0);
    LudingForce lf;
    Law2_ScGeom_HealPhys_Luding::go<Fx>(g, phys, kc, v.dt, h, lf);
    if (v.steps) v.steps[k] = contactStep<Fx>(pr.i, pr.j, g, phys, kc, v.deltaMax[k], h, lf, v.xi != nullptr, v.dt);
    v.deltaMax[k] = h.deltaMax;
    if (v.snapshot) v.snapshot[k] = NormalSnapshot{lf.fn, g.delta, g.deltaDot};
    f = lf.fn * g.normal;
    if (Fx::friction) {
        if (v.xi) v.xi[k] = h.xi;
        f += lf.ft;
        const Vector3r nxft = cross(g.normal, lf.ft);
        ti = -g.armI * nxft;  // q_i = -a'_i n × f_t
        tj = -g.armJ * nxft;  // q_j = -a'_j n × f_t
    }
    return true;
}

PairView makeView(Scene& s, const std::vector<Real>& deltaStar, const std::vector<Real>& slope,
                  const std::vector<Vector3r>& shift, const std::vector<HealPhys>& unitPhys, std::size_t nMat,
                  std::int32_t onlyMaterial) {
    Particles& p = s.particles;
    ContactStore& c = s.contacts;
    return PairView{c.pairs.data(), p.pos.data(), p.vel.data(), p.angVel.data(),
                    s.cell.enabled ? shift.data() : nullptr, p.radius.data(), p.kc.data(), deltaStar.data(),
                    slope.data(), p.material.data(), p.force.data(), p.torque.data(),
                    c.tangential ? c.xi.data() : nullptr, c.deltaMax.data(),
                    c.snapshot.empty() ? nullptr : c.snapshot.data(), c.logSteps ? c.steps.data() : nullptr,
                    unitPhys.data(),
                    onlyMaterial >= 0 ? &unitPhys[onlyMaterial * (nMat + 1)] : nullptr, nMat, s.dt};
}

// The pair index of the next cross pair, or past every pair when none is left: the pair loops
// compare it with their index in a register instead of loading a flag for every pair.
inline std::size_t nextCrossPair(const CrossPair* cross, const CrossPair* crossEnd) {
    return cross != crossEnd ? static_cast<std::size_t>(cross->pair) : ~std::size_t(0);
}

// Pairs [k0, k1), whole runs of one i (sorted by i), summed in pair order: particle i's force and
// torque stay in registers over its run (the same additions in the same order as adding to memory
// each time), j's are added to memory. With several threads (Cross) a cross pair (the next of
// [cross, crossEnd), in pair order) takes j's data from its halo slot and leaves j's side to j's
// owner, which computed it already (mirrorSum): a particle's cross pairs come first in pair
// order, since their i belong to earlier threads.
template <class Fx, bool Cross>
HEALDEM_INLINE void blockSum(const PairView& view, std::size_t k0, std::size_t k1, const CrossPair* cross,
                             const CrossPair* crossEnd, const CrossHalo* halo, HealPhys& phys, std::size_t& last) {
    const PairView v = view;  // a copy of its own (PairView)
    Vector3r f, ti = Vector3r::Zero(), tj = Vector3r::Zero();  // torques stay 0 without friction
    [[maybe_unused]] std::size_t nextCross = Cross ? nextCrossPair(cross, crossEnd) : 0;
    for (std::size_t k = k0; k < k1;) {
        const std::int32_t i = v.pairs[k].i;
        Vector3r fi = v.force[i], qi = Fx::friction ? v.torque[i] : Vector3r::Zero();
        const Vector3r xi = v.pos[i];  // a local: the force stores below cannot touch it
        for (; k < k1 && v.pairs[k].i == i; ++k) {
            const std::int32_t j = v.pairs[k].j;
            if (Cross && k == nextCross) {
                const CrossHalo& h = halo[(cross++)->slot];
                nextCross = nextCrossPair(cross, crossEnd);
                if (!pairForce<Fx>(v, k, xi, v.vel[i], v.angVel[i], h.pos, h.vel, h.angVel, phys, last, f, ti, tj))
                    continue;
                fi += f;
                if (Fx::friction) qi += ti;
                continue;
            }
            if (!pairForce<Fx>(v, k, xi, v.vel[i], v.angVel[i], v.pos[j], v.vel[j], v.angVel[j], phys, last, f, ti, tj))
                continue;
            fi += f;
            if (Fx::friction) qi += ti;
            v.force[j] -= f;
            if (Fx::friction) v.torque[j] += tj;
        }
        v.force[i] = fi;
        if (Fx::friction) v.torque[i] = qi;
    }
}

// j's side of cross entries [e0, e1) (ThreadPlan.hpp) for j's owner, in entry order, which is
// (j, i): m is the view of the entries (their pairs, constants and this thread's copy of their
// history), i's data from its halo slot haloI[e].
template <class Fx>
HEALDEM_INLINE void mirrorSum(const PairView& view, std::size_t e0, std::size_t e1, const std::int32_t* haloI,
                              const CrossHalo* halo, HealPhys& phys, std::size_t& last) {
    const PairView m = view;  // a copy of its own (PairView)
    Vector3r f, ti = Vector3r::Zero(), tj = Vector3r::Zero();
    for (std::size_t e = e0; e < e1; ++e) {
        const std::int32_t j = m.pairs[e].j;
        const CrossHalo& h = halo[haloI[e]];
        if (!pairForce<Fx>(m, e, h.pos, h.vel, h.angVel, m.pos[j], m.vel[j], m.angVel[j], phys, last, f, ti, tj))
            continue;
        m.force[j] -= f;
        if (Fx::friction) m.torque[j] += tj;
    }
}

// The pairs [k0, k1) a batch of lanes::kWidth touching pairs at a time: the touching pairs take
// the next lane (the others' history dropped), each full batch's geometry and law run in vector
// registers (dem/LudingLanes.hpp: the scalar law's numbers, bit for bit), then the forces are added
// in pair order, as blockSum adds them: the same sums in the same order (and the j sides of cross
// entries as mirrorSum adds them).
template <class Fx>
struct Batch {
    static constexpr std::size_t W = lanes::kWidth;
    using B = lanes::Batch;
    alignas(64) Real rx[W], ry[W], rz[W], ai[W], aj[W], kci[W], kcj[W], dm[W];
    alignas(64) Real k1[W], kt[W], gn[W], gt[W], mu[W], ds[W], sl[W];  // ds, sl: δ* and the slope for a12 = 1
    alignas(64) Real vx[W], vy[W], vz[W];  // v_i - v_j (the geometry's first operation, done here)
    alignas(64) Real wix[W], wiy[W], wiz[W], wjx[W], wjy[W], wjz[W];
    alignas(64) Real xix[W], xiy[W], xiz[W];
    // results
    alignas(64) Real fx[W], fy[W], fz[W], tix[W], tiy[W], tiz[W], tjx[W], tjy[W], tjz[W];
    alignas(64) Real fn[W], delta[W], deltaDot[W];
    std::size_t k[W];

    static B at(const Real* a) { return B::load_aligned(a); }
    static lanes::V3<B> at3(const Real* x, const Real* y, const Real* z) { return {at(x), at(y), at(z)}; }

    // The material pair's constants in lane l.
    HEALDEM_INLINE void constants(std::size_t l, const HealPhys& u) {
        k1[l] = u.k1, gn[l] = u.gamma_n, ds[l] = u.deltaStar, sl[l] = u.plasticSlope;
        if (Fx::friction) kt[l] = u.kt, gt[l] = u.gamma_t, mu[l] = u.mu;
    }
    // With one material every lane's constants are the same: set once, never staged.
    explicit Batch(const PairView& v) : uniform(v.onlyPhys != nullptr) {
        if (uniform)
            for (std::size_t l = 0; l < W; ++l) constants(l, *v.onlyPhys);
    }
    const bool uniform;

    // Lane l: pair k (touching), its constants and history; i and j moving as in the view's arrays
    // or, for the other thread's side of a cross pair, as in its halo slot.
    HEALDEM_INLINE void take(const PairView& v, std::size_t l, std::size_t kk, Real x, Real y, Real z) {
        const Pair& pr = v.pairs[kk];
        take(v, l, kk, x, y, z, v.vel[pr.i], v.angVel[pr.i], v.vel[pr.j], v.angVel[pr.j]);
    }
    HEALDEM_INLINE void take(const PairView& v, std::size_t l, std::size_t kk, Real x, Real y, Real z,
                             const Vector3r& vi, const Vector3r& wi, const Vector3r& vj, const Vector3r& wj) {
        const Pair& pr = v.pairs[kk];
        constexpr bool velocity = Fx::normalViscosity || Fx::friction;
        k[l] = kk;
        rx[l] = x, ry[l] = y, rz[l] = z;
        ai[l] = v.radius[pr.i], aj[l] = v.radius[pr.j];
        if (!uniform) constants(l, v.unitPhys[v.material[pr.i] * v.nMat + v.material[pr.j]]);
        if (Fx::adhesion) kci[l] = v.kc[pr.i], kcj[l] = v.kc[pr.j];
        dm[l] = v.deltaMax[kk];
        if (velocity) {
            vx[l] = vi[0] - vj[0], vy[l] = vi[1] - vj[1], vz[l] = vi[2] - vj[2];
        }
        if (Fx::friction) {
            wix[l] = wi[0], wiy[l] = wi[1], wiz[l] = wi[2], wjx[l] = wj[0], wjy[l] = wj[1], wjz[l] = wj[2];
            const Vector3r x = v.xi ? v.xi[kk] : Vector3r::Zero();
            xix[l] = x[0], xiy[l] = x[1], xiz[l] = x[2];
        }
    }
    // Lanes past `used` repeat lane 0 (their results are not read).
    HEALDEM_INLINE void pad(std::size_t used) {
        for (std::size_t l = used; l < W; ++l) {
            Real* all[] = {rx, ry, rz, ai, aj, kci, kcj, dm, ds, sl, k1, kt, gn, gt, mu, vx, vy, vz,
                           wix, wiy, wiz, wjx, wjy, wjz, xix, xiy, xiz};
            for (Real* a : all) a[l] = a[0];
        }
    }
    HEALDEM_INLINE void compute(Real dt) {
        constexpr bool velocity = Fx::normalViscosity || Fx::friction;
        lanes::Contact<B> c;
        c.rij = at3(rx, ry, rz);
        c.ai = at(ai), c.aj = at(aj);
        if (velocity) c.vij = at3(vx, vy, vz);
        if (Fx::friction) c.wi = at3(wix, wiy, wiz), c.wj = at3(wjx, wjy, wjz);
        lanes::geometry<velocity, Fx::friction>(c);
        // The pair's δ* and plastic slope from its a12 (Ip2's scaleToContact, as the scalar kernel's
        // arrays hold them): two divisions a batch instead of two values staged a lane.
        const B a12 = B(2) * c.ai * c.aj / (c.ai + c.aj);
        c.deltaStar = at(ds) * a12, c.slope = at(sl) / a12;
        c.kc = Fx::adhesion ? lanes::harmonicMeanOf(at(kci), at(kcj)) : B(0);  // contactKc
        c.k1 = at(k1), c.gammaN = at(gn), c.deltaMax = at(dm);
        lanes::normal<Fx>(c);
        c.deltaMax.store_aligned(dm);
        c.fn.store_aligned(fn);
        c.delta.store_aligned(delta);
        (velocity ? c.deltaDot : B(0)).store_aligned(deltaDot);  // the scalar ScGeom's δ̇ is 0 without velocities
        lanes::V3<B> f = c.fn * c.normal;  // f = fn n (+ ft)
        if (Fx::friction) {
            c.kt = at(kt), c.gammaT = at(gt), c.mu = at(mu), c.xi = at3(xix, xiy, xiz);
            lanes::tangential<Fx>(c, B(dt));
            c.xi.x.store_aligned(xix), c.xi.y.store_aligned(xiy), c.xi.z.store_aligned(xiz);
            f = f + c.ft;
            const lanes::V3<B> nxft = lanes::cross(c.normal, c.ft);
            const lanes::V3<B> ti = (-c.armI) * nxft, tj = (-c.armJ) * nxft;
            ti.x.store_aligned(tix), ti.y.store_aligned(tiy), ti.z.store_aligned(tiz);
            tj.x.store_aligned(tjx), tj.y.store_aligned(tjy), tj.z.store_aligned(tjz);
        }
        f.x.store_aligned(fx), f.y.store_aligned(fy), f.z.store_aligned(fz);
    }
};

// Contacts a vector register at a time where that is faster: with friction (1.22x measured);
// without it the law is too short to pay for staging its inputs (0.83x, doc/benchmarks/log.md).
template <class Fx>
constexpr bool batches = Fx::friction;

// A lane's history written back to the view (pair k's, or an entry's in the entries' view).
template <class Fx>
HEALDEM_INLINE void keepHistory(const PairView& v, const Batch<Fx>& b, std::size_t l, std::size_t k) {
    v.deltaMax[k] = b.dm[l];
    if (v.snapshot) v.snapshot[k] = NormalSnapshot{b.fn[l], b.delta[l], b.deltaDot[l]};
    if (Fx::friction && v.xi) v.xi[k] = Vector3r(b.xix[l], b.xiy[l], b.xiz[l]);
}

template <class Fx, bool Cross>
void batchedSum(const PairView& view, std::size_t k0, std::size_t k1, const CrossPair* cross,
                const CrossPair* crossEnd, const CrossHalo* halo) {
    const PairView v = view;  // a copy of its own (PairView)
    Batch<Fx> b(v);
    [[maybe_unused]] unsigned crossLanes = 0;  // bit l: lane l holds a cross pair (j's side is not added here)
    [[maybe_unused]] std::size_t nextCross = Cross ? nextCrossPair(cross, crossEnd) : 0;
    std::int32_t cur = -1;
    Vector3r fi = Vector3r::Zero(), qi = Vector3r::Zero();
    // Particle i's force stays in registers over its run, as in blockSum.
    auto to = [&](std::int32_t i) __attribute__((always_inline)) {
        if (i == cur) return;
        if (cur >= 0) {
            v.force[cur] = fi;
            if (Fx::friction) v.torque[cur] = qi;
        }
        cur = i;
        fi = v.force[i];
        if (Fx::friction) qi = v.torque[i];
    };
    // Inlined at each call, whatever GCC's estimate of its size: i's force, which it updates, then
    // stays in registers across it (left to GCC, a variant of this loop with one more call site
    // ran 23 % slower on one thread, and this one on two threads 1 %, benchmarks/log.md 2026-12-24).
    auto flush = [&](std::size_t used) __attribute__((always_inline)) {
        b.pad(used);
        b.compute(v.dt);
        for (std::size_t l = 0; l < used; ++l) {
            const std::size_t k = b.k[l];
            const Pair& pr = v.pairs[k];
            keepHistory(v, b, l, k);
            to(pr.i);
            const Vector3r f(b.fx[l], b.fy[l], b.fz[l]);
            fi += f;
            if (Fx::friction) qi += Vector3r(b.tix[l], b.tiy[l], b.tiz[l]);
            if constexpr (Cross)
                if (crossLanes >> l & 1) continue;
            v.force[pr.j] -= f;
            if (Fx::friction) v.torque[pr.j] += Vector3r(b.tjx[l], b.tjy[l], b.tjz[l]);
        }
        if constexpr (Cross) crossLanes = 0;
    };
    std::size_t used = 0;
    for (std::size_t k = k0; k < k1; ++k) {
        Real rx, ry, rz;
        const Pair& pr = v.pairs[k];
        // A cross pair apart (j's data from its halo slot), and a plain pair staged by the take
        // that reads the view's arrays: merged into one expression, the one-thread loop kept two
        // more values in registers and ran 2-3 % slower (benchmarks/log.md 2026-12-22).
        if constexpr (Cross) {
            if (k == nextCross) {
                const CrossHalo& h = halo[(cross++)->slot];
                nextCross = nextCrossPair(cross, crossEnd);
                if (!laneTouches(v, k, v.pos[pr.i], h.pos, rx, ry, rz)) {
                    dropHistory(v, k);
                    continue;
                }
                crossLanes |= 1u << used;
                b.take(v, used++, k, rx, ry, rz, v.vel[pr.i], v.angVel[pr.i], h.vel, h.angVel);
                if (used == Batch<Fx>::W) {
                    flush(used);
                    used = 0;
                }
                continue;
            }
        }
        if (!laneTouches(v, k, v.pos[pr.i], v.pos[pr.j], rx, ry, rz)) {
            dropHistory(v, k);
            continue;
        }
        b.take(v, used++, k, rx, ry, rz);
        if (used == Batch<Fx>::W) {
            flush(used);
            used = 0;
        }
    }
    if (used) flush(used);
    if (cur >= 0) {
        v.force[cur] = fi;
        if (Fx::friction) v.torque[cur] = qi;
    }
}

// mirrorSum a batch of lanes at a time.
template <class Fx>
void batchedMirror(const PairView& view, std::size_t e0, std::size_t e1, const std::int32_t* haloI,
                   const CrossHalo* halo) {
    const PairView m = view;  // a copy of its own (PairView)
    Batch<Fx> b(m);
    auto flush = [&](std::size_t used) __attribute__((always_inline)) {
        b.pad(used);
        b.compute(m.dt);
        for (std::size_t l = 0; l < used; ++l) {
            const std::size_t e = b.k[l];
            const std::int32_t j = m.pairs[e].j;
            keepHistory(m, b, l, e);
            m.force[j] -= Vector3r(b.fx[l], b.fy[l], b.fz[l]);
            if (Fx::friction) m.torque[j] += Vector3r(b.tjx[l], b.tjy[l], b.tjz[l]);
        }
    };
    std::size_t used = 0;
    for (std::size_t e = e0; e < e1; ++e) {
        Real rx, ry, rz;
        const std::int32_t j = m.pairs[e].j;
        const CrossHalo& h = halo[haloI[e]];
        if (!laneTouches(m, e, h.pos, m.pos[j], rx, ry, rz)) {
            dropHistory(m, e);
            continue;
        }
        b.take(m, used++, e, rx, ry, rz, h.vel, h.angVel, m.vel[j], m.angVel[j]);
        if (used == Batch<Fx>::W) {
            flush(used);
            used = 0;
        }
    }
    if (used) flush(used);
}

// The wall contacts a batch of lanes::kWidth at a time: each touching contact's geometry
// (Ig2_Wall_Sphere_ScGeom, an axis normal) and constants staged, the law in vector registers,
// then the forces added contact by contact in (wall, particle) order, as the scalar loop adds them.
template <class Fx>
struct WallBatch {
    static constexpr std::size_t W = lanes::kWidth;
    using B = lanes::Batch;
    alignas(64) Real delta[W], nx[W], ny[W], nz[W], dd[W], vtx[W], vty[W], vtz[W];
    alignas(64) Real k1[W], kt[W], gn[W], gt[W], mu[W], ds[W], sl[W], kc[W], dm[W], xix[W], xiy[W], xiz[W];
    alignas(64) Real fn[W], ftx[W], fty[W], ftz[W];
    Real armI[W];
    std::size_t i[W], wall[W];
    Real* load[W];
    char* contact[W];

    static B at(const Real* a) { return B::load_aligned(a); }
    static lanes::V3<B> at3(const Real* x, const Real* y, const Real* z) { return {at(x), at(y), at(z)}; }

    HEALDEM_INLINE void take(std::size_t l, std::size_t w, std::size_t ii, Real* ld, char* c, const ScGeom& g,
                             const HealPhys& p, Real kcw, const HealHistory& h) {
        i[l] = ii, wall[l] = w, load[l] = ld, contact[l] = c, armI[l] = g.armI;
        delta[l] = g.delta, dd[l] = g.deltaDot;
        nx[l] = g.normal[0], ny[l] = g.normal[1], nz[l] = g.normal[2];
        vtx[l] = g.vt[0], vty[l] = g.vt[1], vtz[l] = g.vt[2];
        k1[l] = p.k1, gn[l] = p.gamma_n, ds[l] = p.deltaStar, sl[l] = p.plasticSlope, kc[l] = kcw;
        dm[l] = h.deltaMax;
        if (Fx::friction) {
            kt[l] = p.kt, gt[l] = p.gamma_t, mu[l] = p.mu;
            xix[l] = h.xi[0], xiy[l] = h.xi[1], xiz[l] = h.xi[2];
        }
    }
    HEALDEM_INLINE void pad(std::size_t used) {  // lanes past `used` repeat lane 0 (not read)
        for (std::size_t l = used; l < W; ++l) {
            Real* all[] = {delta, nx, ny, nz, dd, vtx, vty, vtz, k1, kt, gn, gt, mu, ds, sl, kc, dm, xix, xiy, xiz};
            for (Real* a : all) a[l] = a[0];
        }
    }
    HEALDEM_INLINE void compute(Real dt) {
        lanes::Contact<B> c;
        c.delta = at(delta), c.deltaDot = at(dd), c.normal = at3(nx, ny, nz), c.vt = at3(vtx, vty, vtz);
        c.k1 = at(k1), c.gammaN = at(gn), c.deltaStar = at(ds), c.slope = at(sl), c.kc = at(kc), c.deltaMax = at(dm);
        lanes::normal<Fx>(c);
        c.deltaMax.store_aligned(dm);
        c.fn.store_aligned(fn);
        if (Fx::friction) {
            c.kt = at(kt), c.gammaT = at(gt), c.mu = at(mu), c.xi = at3(xix, xiy, xiz);
            lanes::tangential<Fx>(c, B(dt));
            c.xi.x.store_aligned(xix), c.xi.y.store_aligned(xiy), c.xi.z.store_aligned(xiz);
            c.ft.x.store_aligned(ftx), c.ft.y.store_aligned(fty), c.ft.z.store_aligned(ftz);
        }
    }
};

// The pairs [k0, k1) (Cross: of a thread's block) and the j sides of entries [e0, e1), batched if
// the kernel batches and `vectorised` asks for it.
template <class Fx, bool Cross>
HEALDEM_INLINE void sumPairs(bool vectorised, const PairView& v, std::size_t k0, std::size_t k1,
                             const CrossPair* cross, const CrossPair* crossEnd, const CrossHalo* halo) {
    if constexpr (batches<Fx>) {
        if (vectorised) return batchedSum<Fx, Cross>(v, k0, k1, cross, crossEnd, halo);
    }
    HealPhys phys{};
    std::size_t last = ~std::size_t(0);
    blockSum<Fx, Cross>(v, k0, k1, cross, crossEnd, halo, phys, last);
}
template <class Fx>
HEALDEM_INLINE void sumMirror(bool vectorised, const PairView& m, std::size_t e0, std::size_t e1,
                              const std::int32_t* haloI, const CrossHalo* halo) {
    if constexpr (batches<Fx>) {
        if (vectorised) return batchedMirror<Fx>(m, e0, e1, haloI, halo);
    }
    HealPhys phys{};
    std::size_t last = ~std::size_t(0);
    mirrorSum<Fx>(m, e0, e1, haloI, halo, phys, last);
}

}  // namespace

void InteractionLoop::start(Scene& scene) {
    if (!scene.walls.empty() && !wallGeometry)
        throw std::invalid_argument("InteractionLoop: the scene has walls but no Ig2_Wall_Sphere_ScGeom functor");
    nMat_ = scene.materials.size();
    unitPhys_.resize(nMat_ * nMat_);
    for (std::size_t a = 0; a < nMat_; ++a)
        for (std::size_t b = 0; b < nMat_; ++b)
            unitPhys_[a * nMat_ + b] = Ip2_HealMat_HealMat_HealPhys::go(healMat(scene, a), healMat(scene, b), 1);
    // The pair loop takes δ* and the plastic slope of each pair from its own arrays (the batched
    // loop scales these a12 = 1 values by the pair's a12) and never needs δf: a NaN makes any
    // reader of the loop's constants that would want it fail loudly instead of reading the value
    // for a12 = 1.
    for (HealPhys& u : unitPhys_) u.deltaF = std::numeric_limits<Real>::quiet_NaN();
    // Materials are set between runs: a run whose particles share one needs no per-pair lookup.
    const auto& mat = scene.particles.material;
    onlyMaterial_ = !mat.empty() && std::all_of(mat.begin(), mat.end(), [&](std::int32_t m) { return m == mat[0]; })
                        ? mat[0]
                        : -1;
    refreshPairConstants(scene);
    relay_ = std::make_unique<WallRelay[]>(scene.threads);
    for (int t = 0; t < scene.threads; ++t)
        for (int b = 0; b < 2; ++b) {
            relay_[t].sum[b].assign(scene.walls.size(), 0);
            relay_[t].count[b].assign(scene.walls.size(), 0);
        }
    plan_.invalidate();  // the run starts with equal shares (Scene::run)
    recheck(scene);
    if (scene.placedByHand()) checkInitialOverlaps(scene);
    firstStep_ = true;
    checkNetwork(scene);  // the contacts a scene brings (a tablet); those of a new list at its first step
}

void InteractionLoop::checkNetwork(const Scene& s) const {
    if (s.forceDt) return;
    const std::vector<Spring> springs = networkSprings(s);
    const std::vector<Real>& mass = s.particles.mass;
    if (s.dt <= gershgorinTimeStep(springs, mass)) return;  // surely stable: no iteration needed
    const Real bound = networkTimeStep(springs, mass);
    if (s.dt <= bound) return;
    const TimeStepInfo info = estimateTimeStep(s);
    std::ostringstream m;
    m.precision(4);
    m << "dt = " << s.dt << " µs is above the stability bound of the contact network at step " << s.step << ": "
      << bound << " µs (" << springs.size() << " touching contacts; " << bound / info.dtStable
      << " of the one-contact bound dt_stable = " << info.dtStable << " µs, which a particle with several contacts "
      << "exceeds: doc/stability.md); the run would not come to rest. Lower dt below " << bound
      << " µs (the recommended dt is " << info.dtRecommended << " µs), or set force_dt = True to run anyway";
    if (firstStep_) throw std::invalid_argument(m.str());
    throw UnstableRunError(m.str());
}

void InteractionLoop::recheck(Scene& scene) {
    unitWallPhys_.resize(scene.walls.size() * nMat_);
    for (std::size_t w = 0; w < scene.walls.size(); ++w)
        for (std::size_t a = 0; a < nMat_; ++a)
            unitWallPhys_[w * nMat_ + a] = Ip2_HealMat_Wall_HealPhys::go(healMat(scene, a), scene.walls[w], 1);
    const Effects& fx = scene.effects;
    // One instantiation per reachable effect set: adhesion, normal viscosity, and friction with
    // or without tangential viscosity (which needs friction): 2 x 2 x 3 = 12 kernels.
    using Table = Kernel[2][2][3];
    static const Table kernels = {
        {{&InteractionLoop::step<EffectSet<0, 0, 0, 0>>, &InteractionLoop::step<EffectSet<0, 1, 0, 0>>,
          &InteractionLoop::step<EffectSet<0, 1, 0, 1>>},
         {&InteractionLoop::step<EffectSet<0, 0, 1, 0>>, &InteractionLoop::step<EffectSet<0, 1, 1, 0>>,
          &InteractionLoop::step<EffectSet<0, 1, 1, 1>>}},
        {{&InteractionLoop::step<EffectSet<1, 0, 0, 0>>, &InteractionLoop::step<EffectSet<1, 1, 0, 0>>,
          &InteractionLoop::step<EffectSet<1, 1, 0, 1>>},
         {&InteractionLoop::step<EffectSet<1, 0, 1, 0>>, &InteractionLoop::step<EffectSet<1, 1, 1, 0>>,
          &InteractionLoop::step<EffectSet<1, 1, 1, 1>>}}};
    if (generalKernel) {
        kernel_ = &InteractionLoop::step<AllEffects>;
        kernelName_ = "general";
    } else {
        const int tangential = fx.friction ? 1 + fx.tangentialViscosity : 0;
        kernel_ = kernels[fx.pairAdhesion][fx.normalViscosity][tangential];
        kernelName_ = fx.describe();
    }
}

void InteractionLoop::refreshPairConstants(const Scene& scene) {
    sizePairConstants(scene);
    setPairConstants(scene, 0, scene.contacts.size());
    pairVersion_ = scene.contacts.version;
}

void InteractionLoop::sizePairConstants(const Scene& scene) {
    const std::size_t m = scene.contacts.size();
    pairDeltaStar_.resize(m);
    pairSlope_.resize(m);
    pairShift_.resize(scene.cell.enabled ? m : 0);
}

void InteractionLoop::setPairConstants(const Scene& scene, std::size_t k0, std::size_t k1) {
    for (std::size_t k = k0; k < k1; ++k)
        pairConstants(scene, k, pairDeltaStar_[k], pairSlope_[k], scene.cell.enabled ? &pairShift_[k] : nullptr);
}

void InteractionLoop::pairConstants(const Scene& scene, std::size_t k, Real& deltaStar, Real& slope,
                                    Vector3r* shift) const {
    const Particles& p = scene.particles;
    const ContactStore& c = scene.contacts;
    const Pair& pr = c.pairs[k];
    const HealPhys phys = scaleToContact(unitPhys_[p.material[pr.i] * nMat_ + p.material[pr.j]],
                                         contactSize(p.radius[pr.i], p.radius[pr.j]));
    deltaStar = phys.deltaStar;
    slope = phys.plasticSlope;
    if (shift)
        for (int a = 0; a < 3; ++a) (*shift)[a] = c.shift[k].s[a] * scene.cell.size[a];
}

void InteractionLoop::mirrorEntries(const Scene& scene) {
    // After every plan (in its serial part, before any thread writes this step's history): j's
    // owner's copy of each cross entry's history, from here on updated by j's owner alone, as
    // i's owner updates the pair's (the same inputs, the same numbers), and its constants.
    if (plan_.plans() == mirrored_) return;
    mirrored_ = plan_.plans();
    const ContactStore& c = scene.contacts;
    const std::size_t m = plan_.entries();
    entryDeltaMax_.resize(m);
    entryXi_.resize(c.tangential ? m : 0);
    entryDeltaStar_.resize(m);
    entrySlope_.resize(m);
    entryShift_.resize(scene.cell.enabled ? m : 0);
    for (std::size_t e = 0; e < m; ++e) {
        const std::size_t k = static_cast<std::size_t>(plan_.entryPair(e));
        entryDeltaMax_[e] = c.deltaMax[k];
        if (c.tangential) entryXi_[e] = c.xi[k];
        pairConstants(scene, k, entryDeltaStar_[e], entrySlope_[e], scene.cell.enabled ? &entryShift_[e] : nullptr);
    }
}

void InteractionLoop::checkInitialOverlaps(Scene& scene) const {
    // A virgin contact (no history) deeper than δ* is a placement error, not physics.
    const Particles& p = scene.particles;
    ContactStore& c = scene.contacts;
    const PairView v = makeView(scene, pairDeltaStar_, pairSlope_, pairShift_, unitPhys_, nMat_, onlyMaterial_);
    for (std::size_t k = 0; k < c.size(); ++k) {
        if (c.deltaMax[k] > 0) continue;
        const Pair& pr = c.pairs[k];
        Vector3r rij;
        if (!pairTouches(v, k, p.pos[pr.i], p.pos[pr.j], rij)) continue;
        const Real distance = rij.norm();
        // The user's indices (the run keeps its own order), the lower first.
        const std::size_t ui = scene.userIndex(pr.i), uj = scene.userIndex(pr.j);
        const std::size_t first = std::min(ui, uj), second = std::max(ui, uj);
        if (!(distance > 0)) {
            std::ostringstream s;
            s << "particles " << first << " and " << second << " have coincident centres (distance 0): they have no "
              << "contact normal and would never interact; place them apart";
            throw std::invalid_argument(s.str());
        }
        const Real delta = p.radius[pr.i] + p.radius[pr.j] - distance;
        const Real deltaStar = pairDeltaStar_[k];
        if (adoptOverlaps && delta > 0) {
            c.deltaMax[k] = std::min(delta, deltaStar);
        } else if (delta > deltaStar) {
            std::ostringstream s;
            s.precision(6);
            s << "particles " << first << " and " << second << " overlap by " << delta << " mm > delta* = " << deltaStar << " mm"
              << " without contact history: place them apart (overlap below delta*), or start such overlaps"
              << " as contacts loaded to delta* with InteractionLoop(adopt_overlaps=True)";
            throw std::invalid_argument(s.str());
        }
    }
    for (std::size_t w = 0; w < scene.walls.size(); ++w) {
        const Wall& wall = scene.walls[w];
        for (std::size_t i = 0; i < p.size(); ++i) {
            if (scene.wallContacts[w].deltaMax[i] > 0) continue;
            const Real delta = p.radius[i] - (p.pos[i][wall.axis] - wall.position) * wall.inwardSign();
            const Real deltaStar = unitWallPhys_[w * nMat_ + p.material[i]].deltaStar * wallContactSize(p.radius[i]);
            if (adoptOverlaps && delta > 0) {
                scene.wallContacts[w].deltaMax[i] = std::min(delta, deltaStar);
            } else if (delta > deltaStar) {
                std::ostringstream s;
                s.precision(6);
                s << "particle " << scene.userIndex(i) << " overlaps wall " << wall.name() << " by " << delta << " mm > delta* = "
                  << deltaStar << " mm without contact history: move it inside (or use adopt_overlaps=True)";
                throw std::invalid_argument(s.str());
            }
        }
    }
}

template <class Fx>
void InteractionLoop::step(Scene& s) {
    Particles& p = s.particles;
    ContactStore& c = s.contacts;
    const int team = s.team();
    if (pairVersion_ != c.version) {
        // A new list: the plan (made by the threads together while its shares hold), then every
        // thread the constants of its own particles' pairs, which only it reads in this step (its
        // block): no barrier after.
        const bool kept = team > 1 && plan_.holds(s);
        if (kept) plan_.count(s, s.rank());
        const bool ok = s.serial([&] {
            checkNetwork(s);
            sizePairConstants(s);
            pairVersion_ = c.version;
            if (kept) {
                plan_.order(s, c.version);
            } else if (team > 1) {
                plan_.make(s, c.version);
            }
            mirrorEntries(s);
        });
        if (!ok) return;
        const Scene::Range r = s.owned();
        setPairConstants(s, c.firstPairOf(r.begin), c.firstPairOf(r.end));
    } else if (team > 1 && plan_.stale(s, c.version) && !s.serial([&] {
                   plan_.make(s, c.version);
                   mirrorEntries(s);
               })) {
        return;
    }
    const PairView v = makeView(s, pairDeltaStar_, pairSlope_, pairShift_, unitPhys_, nMat_, onlyMaterial_);
    const bool batched = vectorised && !c.logSteps;  // the energy balance's records come from the scalar law
    if (team == 1) {
        sumPairs<Fx, false>(batched, v, 0, c.size(), nullptr, nullptr, nullptr);
        walls<Fx>(s);
        sumWallLoads(s);
        return;
    }
    // Several threads: this thread's halo slots, the j sides of its cross entries, then its block
    // (ThreadPlan.hpp).
    const int t = s.rank();
    if (plan_.rebalanceDue(t) && !s.serial([&] {
            plan_.rebalance(s);
            mirrorEntries(s);
        }))
        return;
    plan_.begin(t);
    plan_.pack<Fx::normalViscosity || Fx::friction, Fx::friction>(t, p);
    plan_.pull<Fx::normalViscosity || Fx::friction, Fx::friction>(t);
    PairView m = v;  // the entries' view: their pairs, constants and this thread's copy of their history
    m.pairs = plan_.entryPairs();
    m.shift = s.cell.enabled ? entryShift_.data() : nullptr;
    m.deltaStar = entryDeltaStar_.data(), m.slope = entrySlope_.data();
    m.xi = c.tangential ? entryXi_.data() : nullptr;
    m.deltaMax = entryDeltaMax_.data();
    m.snapshot = nullptr, m.steps = nullptr;  // records are i's owner's
    sumMirror<Fx>(batched, m, plan_.entryBegin(t), plan_.entryEnd(t), plan_.entryHaloI(), plan_.halo(t));
    sumPairs<Fx, true>(batched, v, plan_.blockBegin(t), plan_.blockEnd(t), plan_.crossBegin(t), plan_.crossEnd(t),
                       plan_.halo(t));
    walls<Fx>(s);
    plan_.end(t);
    sumWallLoads(s);
}

template <class Fx>
void InteractionLoop::walls(Scene& s) {
    // The wall contacts' effects are the pairs' and the walls' adhesion: adhesive walls with no
    // adhesive particle (the preparation's x walls) take the adhesive kernel, the pairs keep theirs.
    if constexpr (!Fx::adhesion) {
        using Adhesive = EffectSet<true, Fx::friction, Fx::normalViscosity, Fx::tangentialViscosity>;
        if (s.effects.adhesion) return wallForces<Adhesive>(s);
    }
    wallForces<Fx>(s);
}

template <class Fx>
void InteractionLoop::wallForces(Scene& s) {
    Particles& p = s.particles;
    const bool tang = Fx::friction && s.effects.friction;  // the general kernel may run without ξ storage
    constexpr bool velocity = Fx::normalViscosity || Fx::friction;
    const Scene::Range r = s.owned();
    // The particles' arrays as raw pointers, as the pair loops' PairView: through the vectors the
    // loop reloaded their data pointers after every store.
    const Vector3r *const pos = p.pos.data(), *const vel = p.vel.data(), *const angVel = p.angVel.data();
    const Real* const radius = p.radius.data();
    const std::int32_t* const material = p.material.data();
    Vector3r *const force = p.force.data(), *const torque = p.torque.data();
    // The law's force on particle i from a wall (the scalar law's order of additions: f_n n, then
    // f_t, and the torque -arm n × f_t as cross() computes it), component by component: built as
    // vectors from the lanes' scalars, GCC packed them through the stack, and the wide loads
    // stalled on the narrow stores (store forwarding, benchmarks/log.md 2026-12-22).
    auto apply = [&](std::size_t i, Real fn, Real n0, Real n1, Real n2, Real f0, Real f1, Real f2, Real arm)
        __attribute__((always_inline)) {
        Vector3r& F = force[i];
        F[0] += fn * n0, F[1] += fn * n1, F[2] += fn * n2;
        if (Fx::friction) {
            F[0] += f0, F[1] += f1, F[2] += f2;
            Vector3r& T = torque[i];
            T[0] -= arm * (n1 * f2 - n2 * f1), T[1] -= arm * (n2 * f0 - n0 * f2), T[2] -= arm * (n0 * f1 - n1 * f0);
        }
    };
    WallBatch<Fx> b;
    std::size_t used = 0;
    const bool batched = batches<Fx> && vectorised && !s.contacts.logSteps;  // as the pairs
    auto flush = [&] {
        if constexpr (batches<Fx>) {
            b.pad(used);
            b.compute(s.dt);
            for (std::size_t l = 0; l < used; ++l) {
                const std::size_t i = b.i[l];
                WallContacts& wc = s.wallContacts[b.wall[l]];
                wc.deltaMax[i] = b.dm[l];
                if (tang) wc.xi[i] = Vector3r(b.xix[l], b.xiy[l], b.xiz[l]);
                apply(i, b.fn[l], b.nx[l], b.ny[l], b.nz[l], b.ftx[l], b.fty[l], b.ftz[l], b.armI[l]);
                *b.load[l] = b.fn[l];
                *b.contact[l] = b.dm[l] > 0;
            }
            used = 0;
        }
    };
    for (std::size_t w = 0; w < s.walls.size(); ++w) {
        const Wall& wall = s.walls[w];
        WallContacts& wc = s.wallContacts[w];
        ContactStep* log = s.contacts.logSteps ? wc.steps.data() : nullptr;
        // The wall's Verlet list (Collider::buildNear), ascending: this thread's part of it.
        std::size_t first, last;
        wc.nearPart(r.begin, r.end, first, last);
        for (std::size_t k = first; k < last; ++k) {
            const std::size_t i = static_cast<std::size_t>(wc.near[k]);
            // The load and whether it is a contact go to arrays of the wall's own, which only
            // this thread reads (sumWallLoads): counted from the particles' δmax, or summed by one
            // thread, their cache lines went back and forth between the cores at every step
            // (benchmarks/log.md 2026-12-22 (k), (m)). A centre on or beyond the wall has stopped
            // the run before (Collider::action).
            Real& load = wc.nearLoad[k];
            char& contact = wc.nearContact[k];
            load = 0;
            contact = 0;
            const Real inside = (pos[i][wall.axis] - wall.position) * wall.inwardSign();
            const Real gap = inside - radius[i];
            if (gap >= 0) {
                if (log) {
                    log[i].touching = false;
                    if (tang && wc.deltaMax[i] != 0) {  // it opened now
                        const Vector3r n = wall.inwardNormal();
                        const Vector3r vij = wall.relativeVelocity(vel[i] + radius[i] * cross(n, angVel[i]));
                        log[i].released = releasedSpring(wc.xi[i], unitWallPhys_[w * nMat_ + material[i]].kt, n, vij, s.dt);
                    }
                }
                if (wc.deltaMax[i] != 0) {
                    wc.deltaMax[i] = 0;
                    if (tang) wc.xi[i].setZero();
                }
                continue;
            }
            ScGeom g{};
            Ig2_Wall_Sphere_ScGeom::go<velocity, Fx::friction>(wall, pos[i], radius[i], vel[i], angVel[i], g);
            const HealPhys phys = scaleToContact(unitWallPhys_[w * nMat_ + material[i]], wallContactSize(radius[i]));
            HealHistory h = loadHistory(wc.deltaMax, wc.xi, i, tang);
            const Real kc = Fx::adhesion ? wall.kc : Real(0);
            if (batched) {
                b.take(used++, w, i, &load, &contact, g, phys, kc, h);
                if (used == WallBatch<Fx>::W) flush();
                continue;
            }
            LudingForce lf;
            Law2_ScGeom_HealPhys_Luding::go<Fx>(g, phys, kc, s.dt, h, lf);
            if (log) log[i] = contactStep<Fx>(static_cast<std::int32_t>(i), -1, g, phys, kc, wc.deltaMax[i], h, lf, tang, s.dt);
            storeHistory(wc.deltaMax, wc.xi, i, tang, h);
            apply(i, lf.fn, g.normal[0], g.normal[1], g.normal[2], lf.ft[0], lf.ft[1], lf.ft[2], g.armI);
            load = lf.fn;
            contact = h.deltaMax > 0;
        }
    }
    if (used) flush();
}

void InteractionLoop::teamChanged(Scene& s) {
    // Thread 0 stepped alone, or the others stop: they all go on from its count.
    for (int t = 1; t < s.threads; ++t) {
        relay_[t].step = relay_[0].step;
        relay_[t].published.store(relay_[0].step, std::memory_order_relaxed);
    }
}

void InteractionLoop::sumWallLoads(Scene& s) {
    const int t = s.rank(), team = s.team();
    if (s.walls.empty()) {  // only the box edges
        if (t == 0)
            for (int a = 0; a < 3; ++a) s.boxAtForces[a] = s.boxLength(a);
        return;
    }
    // Loads in particle order over each wall's Verlet list (deterministic: the particles off the
    // list touch nothing), the threads' parts in turn: the additions of one thread, in its order.
    WallRelay& me = relay_[t];
    const std::uint64_t step = ++me.step;
    const int slot = static_cast<int>(step & 1);
    const WallRelay* before = nullptr;
    if (t > 0) {
        before = &relay_[t - 1];
        std::uint64_t seen = 0;
        double waited = 0;
        awaitPublished(before->published, step, seen, waited);
    }
    const Scene::Range r = s.owned();
    for (std::size_t w = 0; w < s.walls.size(); ++w) {
        const WallContacts& wc = s.wallContacts[w];
        std::size_t first, last;
        wc.nearPart(r.begin, r.end, first, last);
        Real sum = before ? before->sum[slot][w] : 0;
        int count = before ? before->count[slot][w] : 0;
        for (std::size_t k = first; k < last; ++k) {
            sum += wc.nearLoad[k];
            count += wc.nearContact[k];
        }
        me.sum[slot][w] = sum;
        me.count[slot][w] = count;
    }
    if (t + 1 < team) {
        me.published.store(step, std::memory_order_release);
        return;
    }
    // The last thread: the walls' loads, areas from the current box. Read in serial parts only
    // (the WallController, a Recorder, Python), after a barrier.
    for (std::size_t w = 0; w < s.walls.size(); ++w) {
        Wall& wall = s.walls[w];
        wall.load = me.sum[slot][w];
        wall.loadPosition = wall.position;
        wall.contacts = me.count[slot][w];
        wall.area = s.boxLength((wall.axis + 1) % 3) * s.boxLength((wall.axis + 2) % 3);
    }
    for (int a = 0; a < 3; ++a) s.boxAtForces[a] = s.boxLength(a);
}

void InteractionLoop::save(StateWriter& w) const {
    saveFields(w, "interaction_loop", *this);
}
void InteractionLoop::load(StateReader& r) {
    loadFields(r, "interaction_loop", *this);
}

}  // namespace healdem

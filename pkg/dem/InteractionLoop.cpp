#include "InteractionLoop.hpp"

#include <omp.h>

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "Ip2_HealMat_HealMat_HealPhys.hpp"
#include "Law2_ScGeom_HealPhys_Luding.hpp"
#include "ScGeom.hpp"

namespace healdem {

namespace {

// The contact history of pair/wall slot k as the law sees it.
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
// make the compiler reload every container's data pointer after each force it adds.
struct PairView {
    const Pair* pairs;
    const Vector3r *pos, *vel, *angVel, *shift;  // shift: null unless periodic
    const Real *radius, *kc, *deltaStar, *slope;
    const std::int32_t* material;
    Vector3r *force, *torque, *xi;  // xi: null without tangential history
    Real* deltaMax;
    const HealPhys* unitPhys;       // per material pair (Ip2 with a12 = 1)
    std::size_t nMat;
    Real dt;
};

// r_ij = r_i - r_j of a candidate pair (with its periodic image shift, if any); true if touching.
HEALDEM_INLINE bool pairTouches(const PairView& v, std::size_t k, Vector3r& rij) {
    const Pair& pr = v.pairs[k];
    rij = v.pos[pr.i] - v.pos[pr.j];
    if (v.shift) rij += v.shift[k];
    const Real sumR = v.radius[pr.i] + v.radius[pr.j];
    return rij.squaredNorm() < sumR * sumR;
}

// A pair that does not touch has no force and no history (MODEL.md normal step 6); most
// candidates are already clear, so write only when there is something to drop.
HEALDEM_INLINE void dropHistory(const PairView& v, std::size_t k) {
    if (v.deltaMax[k] != 0) {
        v.deltaMax[k] = 0;
        if (v.xi) v.xi[k].setZero();
    }
}

// Force on i and torques on i and j of candidate pair k, its history updated; false if it does
// not touch (or its centres coincide: no normal; unreachable after validation, which refuses
// overlaps beyond δ*). `phys` holds the material pair's Ip2 mix, copied only when the material
// pair differs from the previous pair's (`last`).
template <class Fx>
HEALDEM_INLINE bool pairForce(const PairView& v, std::size_t k, HealPhys& phys, std::size_t& last, Vector3r& f,
                              Vector3r& ti, Vector3r& tj) {
    Vector3r rij;
    ScGeom g{};
    const Pair& pr = v.pairs[k];
    constexpr bool velocity = Fx::normalViscosity || Fx::friction;
    if (!pairTouches(v, k, rij) ||
        !Ig2_Sphere_Sphere_ScGeom::go<velocity, Fx::friction>(rij, v.radius[pr.i], v.radius[pr.j], v.vel[pr.i],
                                                              v.vel[pr.j], v.angVel[pr.i], v.angVel[pr.j], g)) {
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
    v.deltaMax[k] = h.deltaMax;
    f = lf.fn * g.normal;
    if (Fx::friction) {
        if (v.xi) v.xi[k] = h.xi;
        f += lf.ft;
        const Vector3r nxft = g.normal.cross(lf.ft);
        ti = -g.armI * nxft;  // q_i = -a'_i n × f_t
        tj = -g.armJ * nxft;  // q_j = -a'_j n × f_t
    }
    return true;
}

PairView makeView(Scene& s, const std::vector<Real>& deltaStar, const std::vector<Real>& slope,
                  const std::vector<Vector3r>& shift, const std::vector<HealPhys>& unitPhys, std::size_t nMat) {
    Particles& p = s.particles;
    ContactStore& c = s.contacts;
    return PairView{c.pairs.data(), p.pos.data(), p.vel.data(), p.angVel.data(),
                    s.cell.enabled ? shift.data() : nullptr, p.radius.data(), p.kc.data(), deltaStar.data(),
                    slope.data(), p.material.data(), p.force.data(), p.torque.data(),
                    c.tangential ? c.xi.data() : nullptr, c.deltaMax.data(), unitPhys.data(), nMat, s.dt};
}

// Pairs [k0, k1), whole runs of one i (sorted by i), summed in pair order: particle i's force and
// torque stay in registers over its run (the same additions in the same order as adding to memory
// each time), j's are added to memory. A cross pair (slot[k] >= 0) was computed already: its i
// side comes from its record, its j side was added by j's owner.
template <class Fx, class Result>
HEALDEM_INLINE void blockSum(const PairView& v, std::size_t k0, std::size_t k1, const std::int32_t* slot,
                             const Result* crossOut, HealPhys& phys, std::size_t& last) {
    Vector3r f, ti, tj;
    for (std::size_t k = k0; k < k1;) {
        const std::int32_t i = v.pairs[k].i;
        Vector3r fi = v.force[i], qi = Fx::friction ? v.torque[i] : Vector3r::Zero();
        for (; k < k1 && v.pairs[k].i == i; ++k) {
            if (slot && slot[k] >= 0) {
                const Result& r = crossOut[slot[k]];
                if (!r.touching) continue;
                fi += r.f;
                if (Fx::friction) qi += r.qi;
                continue;
            }
            if (!pairForce<Fx>(v, k, phys, last, f, ti, tj)) continue;
            const std::int32_t j = v.pairs[k].j;
            fi += f;
            v.force[j] -= f;
            if (Fx::friction) {
                qi += ti;
                v.torque[j] += tj;
            }
        }
        v.force[i] = fi;
        if (Fx::friction) v.torque[i] = qi;
    }
}

}  // namespace

void InteractionLoop::start(Scene& scene) {
    if (!scene.walls.empty() && !wallGeometry)
        throw std::invalid_argument("InteractionLoop: the scene has walls but no Ig2_Wall_Sphere_ScGeom functor");
    nMat_ = scene.materials.size();
    unitPhys_.resize(nMat_ * nMat_);
    for (std::size_t a = 0; a < nMat_; ++a)
        for (std::size_t b = 0; b < nMat_; ++b)
            unitPhys_[a * nMat_ + b] = Ip2_HealMat_HealMat_HealPhys::go(scene.materials[a], scene.materials[b], 1);
    unitWallPhys_.resize(scene.walls.size() * nMat_);
    for (std::size_t w = 0; w < scene.walls.size(); ++w)
        for (std::size_t a = 0; a < nMat_; ++a)
            unitWallPhys_[w * nMat_ + a] = Ip2_HealMat_Wall_HealPhys::go(scene.materials[a], scene.walls[w], 1);
    wallLoad_.assign(scene.walls.size() * scene.particles.size(), 0);
    refreshPairConstants(scene);
    checkInitialOverlaps(scene);

    const Effects& fx = scene.effects;
    // One instantiation per effect set (adhesion, friction, normal and tangential viscosity).
    using Table = Kernel[2][2][2][2];
    static const Table kernels = {
        {{{&InteractionLoop::step<EffectSet<0, 0, 0, 0>>, &InteractionLoop::step<EffectSet<0, 0, 0, 1>>},
          {&InteractionLoop::step<EffectSet<0, 0, 1, 0>>, &InteractionLoop::step<EffectSet<0, 0, 1, 1>>}},
         {{&InteractionLoop::step<EffectSet<0, 1, 0, 0>>, &InteractionLoop::step<EffectSet<0, 1, 0, 1>>},
          {&InteractionLoop::step<EffectSet<0, 1, 1, 0>>, &InteractionLoop::step<EffectSet<0, 1, 1, 1>>}}},
        {{{&InteractionLoop::step<EffectSet<1, 0, 0, 0>>, &InteractionLoop::step<EffectSet<1, 0, 0, 1>>},
          {&InteractionLoop::step<EffectSet<1, 0, 1, 0>>, &InteractionLoop::step<EffectSet<1, 0, 1, 1>>}},
         {{&InteractionLoop::step<EffectSet<1, 1, 0, 0>>, &InteractionLoop::step<EffectSet<1, 1, 0, 1>>},
          {&InteractionLoop::step<EffectSet<1, 1, 1, 0>>, &InteractionLoop::step<EffectSet<1, 1, 1, 1>>}}}};
    if (generalKernel) {
        kernel_ = &InteractionLoop::step<AllEffects>;
        kernelName_ = "general";
    } else {
        kernel_ = kernels[fx.adhesion][fx.friction][fx.normalViscosity][fx.tangentialViscosity];
        kernelName_ = fx.describe();
    }
}

void InteractionLoop::refreshPairConstants(const Scene& scene) {
    const Particles& p = scene.particles;
    const ContactStore& c = scene.contacts;
    pairDeltaStar_.resize(c.size());
    pairSlope_.resize(c.size());
    pairShift_.resize(scene.cell.enabled ? c.size() : 0);
    for (std::size_t k = 0; k < c.size(); ++k) {
        const Pair& pr = c.pairs[k];
        const HealPhys phys = scaleToContact(unitPhys_[p.material[pr.i] * nMat_ + p.material[pr.j]],
                                             contactSize(p.radius[pr.i], p.radius[pr.j]));
        pairDeltaStar_[k] = phys.deltaStar;
        pairSlope_[k] = phys.plasticSlope;
        if (scene.cell.enabled)
            for (int a = 0; a < 3; ++a) pairShift_[k][a] = pr.shift[a] * scene.cell.size[a];
    }
    pairVersion_ = c.version;
}

void InteractionLoop::checkInitialOverlaps(Scene& scene) const {
    // A virgin contact (no history) deeper than δ* is a placement error, not physics.
    const Particles& p = scene.particles;
    ContactStore& c = scene.contacts;
    const PairView v = makeView(scene, pairDeltaStar_, pairSlope_, pairShift_, unitPhys_, nMat_);
    for (std::size_t k = 0; k < c.size(); ++k) {
        if (c.deltaMax[k] > 0) continue;
        const Pair& pr = c.pairs[k];
        Vector3r rij;
        if (!pairTouches(v, k, rij)) continue;
        const Real delta = p.radius[pr.i] + p.radius[pr.j] - rij.norm();
        const Real deltaStar = pairDeltaStar_[k];
        if (adoptOverlaps && delta > 0) {
            c.deltaMax[k] = std::min(delta, deltaStar);
        } else if (delta > deltaStar) {
            std::ostringstream s;
            s.precision(6);
            s << "particles " << pr.i << " and " << pr.j << " overlap by " << delta << " > delta* = " << deltaStar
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
                s << "particle " << i << " overlaps wall " << wall.name() << " by " << delta << " > delta* = "
                  << deltaStar << " without contact history: move it inside (or use adopt_overlaps=True)";
                throw std::invalid_argument(s.str());
            }
        }
    }
}

void InteractionLoop::planBlocks(const Scene& scene, int threads) {
    // Split the particles into `threads` blocks [blockFirst_[t], blockFirst_[t+1]); block t owns
    // its particles' pairs as i (a contiguous range, the pairs being sorted by i). A pair whose j
    // lies in a later block is a cross pair: computed first, by all threads, into a record, so
    // that j's owner can add it before any of its own pairs, exactly where the one-thread order
    // puts it. A thread's work is then its block's other pairs plus a share of the cross pairs;
    // with W(B) = #pairs with i < B + #pairs with j < B, equal steps of W balance it (exactly for
    // two threads: both then get (P + C)/2 - C/2... i.e. P/2 pair evaluations).
    const ContactStore& c = scene.contacts;
    const std::size_t n = scene.particles.size(), nPairs = c.size();
    std::vector<std::int64_t> weight(n + 1, 0);  // prefix sums of W
    for (const Pair& pr : c.pairs) {
        ++weight[pr.i + 1];
        ++weight[pr.j + 1];
    }
    for (std::size_t q = 0; q < n; ++q) weight[q + 1] += weight[q];
    blockFirst_.assign(threads + 1, static_cast<std::int32_t>(n));
    blockPair_.assign(threads + 1, static_cast<std::int64_t>(nPairs));
    blockFirst_[0] = 0;
    blockPair_[0] = 0;
    for (int t = 1; t < threads; ++t) {
        const std::int64_t target = weight[n] * t / threads;
        const auto b = std::lower_bound(weight.begin(), weight.end(), target) - weight.begin();
        blockFirst_[t] = std::max(blockFirst_[t - 1], static_cast<std::int32_t>(std::min<std::ptrdiff_t>(b, n)));
        const Pair key{blockFirst_[t], -1, {0, 0, 0}};
        blockPair_[t] = std::lower_bound(c.pairs.begin(), c.pairs.end(), key) - c.pairs.begin();
    }
    std::vector<std::int32_t> blockOf(n);
    for (int t = 0; t < threads; ++t)
        for (std::int32_t q = blockFirst_[t]; q < blockFirst_[t + 1]; ++q) blockOf[q] = t;
    cross_.clear();
    crossSlot_.assign(nPairs, -1);
    crossJStart_.assign(n + 1, 0);
    for (std::size_t k = 0; k < nPairs; ++k) {
        if (blockOf[c.pairs[k].j] == blockOf[c.pairs[k].i]) continue;
        crossSlot_[k] = static_cast<std::int32_t>(cross_.size());
        cross_.push_back(static_cast<std::int32_t>(k));
        ++crossJStart_[c.pairs[k].j + 1];
    }
    for (std::size_t q = 0; q < n; ++q) crossJStart_[q + 1] += crossJStart_[q];
    crossJ_.resize(cross_.size());
    std::vector<std::int32_t> fill(crossJStart_.begin(), crossJStart_.end() - 1);
    for (std::size_t x = 0; x < cross_.size(); ++x) crossJ_[fill[c.pairs[cross_[x]].j]++] = static_cast<std::int32_t>(x);
    crossOut_.resize(cross_.size());
    blockVersion_ = c.version;
    blockThreads_ = threads;
}

template <class Fx>
void InteractionLoop::step(Scene& s) {
    Particles& p = s.particles;
    ContactStore& c = s.contacts;
    if (pairVersion_ != c.version) refreshPairConstants(s);
    const PairView v = makeView(s, pairDeltaStar_, pairSlope_, pairShift_, unitPhys_, nMat_);
    HealPhys phys{};
    std::size_t last = ~std::size_t(0);
    if (s.threads == 1) {
        blockSum<Fx, PairResult>(v, 0, c.size(), nullptr, nullptr, phys, last);
    } else {
        if (blockVersion_ != c.version || blockThreads_ != s.threads) planBlocks(s, s.threads);
        const long nCross = static_cast<long>(cross_.size());
#pragma omp parallel num_threads(s.threads) firstprivate(phys, last)
        {
            const PairView tv = v;  // this thread's own copy: kept in registers, never reloaded
            // 1. Cross pairs, shared among all threads.
#pragma omp for schedule(static)
            for (long x = 0; x < nCross; ++x) {
                PairResult& r = crossOut_[x];
                r.touching = pairForce<Fx>(tv, cross_[x], phys, last, r.f, r.qi, r.qj);
            }
            // 2. Each thread its block: first the cross pairs' j sides (smaller pair indices than
            //    any pair of the block), then the block's pairs in order.
            const int t = omp_get_thread_num();
            for (std::int32_t q = blockFirst_[t]; q < blockFirst_[t + 1]; ++q) {
                for (std::int32_t e = crossJStart_[q]; e < crossJStart_[q + 1]; ++e) {
                    const PairResult& r = crossOut_[crossJ_[e]];
                    if (!r.touching) continue;
                    p.force[q] -= r.f;
                    if (Fx::friction) p.torque[q] += r.qj;
                }
            }
            blockSum<Fx>(tv, blockPair_[t], blockPair_[t + 1], crossSlot_.data(), crossOut_.data(), phys, last);
        }
    }
    wallForces<Fx>(s);
}

template <class Fx>
void InteractionLoop::wallForces(Scene& s) {
    Particles& p = s.particles;
    const long n = static_cast<long>(p.size());
    const std::size_t nw = s.walls.size();
    const bool tang = Fx::friction && s.effects.friction;  // the general kernel may run without ξ storage
    constexpr bool velocity = Fx::normalViscosity || Fx::friction;
    if (nw > 0) {
#pragma omp parallel for schedule(static) num_threads(s.threads) if (parallelWorth(s, p.size()))
        for (long i = 0; i < n; ++i) {
            for (std::size_t w = 0; w < nw; ++w) {
                const Wall& wall = s.walls[w];
                WallContacts& wc = s.wallContacts[w];
                Real& load = wallLoad_[w * n + i];
                load = 0;
                // Cheap rejection before the full geometry: most particles touch no wall.
                const Real gap = (p.pos[i][wall.axis] - wall.position) * wall.inwardSign() - p.radius[i];
                if (gap >= 0) {
                    if (wc.deltaMax[i] != 0) {
                        wc.deltaMax[i] = 0;
                        if (tang) wc.xi[i].setZero();
                    }
                    continue;
                }
                ScGeom g{};
                Ig2_Wall_Sphere_ScGeom::go<velocity, Fx::friction>(wall, p.pos[i], p.radius[i], p.vel[i], p.angVel[i], g);
                const HealPhys phys = scaleToContact(unitWallPhys_[w * nMat_ + p.material[i]], wallContactSize(p.radius[i]));
                HealHistory h = loadHistory(wc.deltaMax, wc.xi, i, tang);
                LudingForce lf;
                Law2_ScGeom_HealPhys_Luding::go<Fx>(g, phys, Fx::adhesion ? wall.kc : Real(0), s.dt, h, lf);
                storeHistory(wc.deltaMax, wc.xi, i, tang, h);
                p.force[i] += lf.fn * g.normal;
                if (Fx::friction) {
                    p.force[i] += lf.ft;
                    p.torque[i] -= g.armI * g.normal.cross(lf.ft);
                }
                load = lf.fn;
            }
        }
    }
    // Loads in particle order (deterministic), areas from the current box.
    for (std::size_t w = 0; w < nw; ++w) {
        Wall& wall = s.walls[w];
        Real sum = 0;
        int count = 0;
        for (long i = 0; i < n; ++i) {
            sum += wallLoad_[w * n + i];
            count += s.wallContacts[w].deltaMax[i] > 0;
        }
        wall.load = sum;
        wall.loadPosition = wall.position;
        wall.contacts = count;
        wall.area = s.boxLength((wall.axis + 1) % 3) * s.boxLength((wall.axis + 2) % 3);
    }
    for (int a = 0; a < 3; ++a) s.boxAtForces[a] = s.boxLength(a);
}

}  // namespace healdem

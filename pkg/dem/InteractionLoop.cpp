#include "InteractionLoop.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <omp.h>

#include "Ip2_HealMat_HealMat_HealPhys.hpp"
#include "Law2_ScGeom_HealPhys_Luding.hpp"
#include "ScGeom.hpp"
#include "../core/StateFile.hpp"

namespace healdem {

namespace {

// Several threads: how often the shares are checked against the threads' measured speeds [steps].
constexpr std::uint64_t kRebalanceEvery = 256;
constexpr std::uint64_t kLastGeneration = (std::uint64_t(1) << 32) - 1;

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

// A pair that does not touch has no force and no history (MODEL.md normal step 6); most
// candidates are already clear, so write only when there is something to drop.
HEALDEM_INLINE void dropHistory(const PairView& v, std::size_t k) {
    if (v.deltaMax[k] != 0) {
        v.deltaMax[k] = 0;
        if (v.xi) v.xi[k].setZero();
    }
}

// Force on i and torques on i and j of candidate pair k, i at xi, j at xj moving with vj, wj (j's
// from the particle arrays, or from the halo for a cross entry); its history updated; false if
// it does not touch (or its centres coincide: no normal; unreachable after validation, which
// refuses overlaps beyond δ*). `phys` holds the material pair's Ip2 mix, copied only when the
// material pair differs from the previous pair's (`last`).
template <class Fx>
HEALDEM_INLINE bool pairForce(const PairView& v, std::size_t k, const Vector3r& xi, const Vector3r& xj,
                              const Vector3r& vj, const Vector3r& wj, HealPhys& phys, std::size_t& last, Vector3r& f,
                              Vector3r& ti, Vector3r& tj) {
    Vector3r rij;
    ScGeom g{};
    const Pair& pr = v.pairs[k];
    constexpr bool velocity = Fx::normalViscosity || Fx::friction;
    if (!pairTouches(v, k, xi, xj, rij) ||
        !Ig2_Sphere_Sphere_ScGeom::go<velocity, Fx::friction>(rij, v.radius[pr.i], v.radius[pr.j], v.vel[pr.i], vj,
                                                              v.angVel[pr.i], wj, g)) {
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

// One thread: no cross entries; j's side goes straight to j.
template <class Fx>
struct NoIntake {
    HEALDEM_INLINE void ready(std::int32_t) {}
    HEALDEM_INLINE void addJ(const PairView& v, std::int32_t j, const Vector3r& f, const Vector3r& tj) {
        v.force[j] -= f;
        if (Fx::friction) v.torque[j] += tj;
    }
};

// Pairs [k0, k1), whole runs of one i (sorted by i), summed in pair order: particle i's force and
// torque stay in registers over its run (the same additions in the same order as adding to memory
// each time), j's are added to memory. A cross pair (slot[k] >= 0) was computed already: its i
// side comes from its record (its j side goes to j's owner). With several threads the intake puts
// the j sides of a particle's cross entries before any other contribution to it (they come first
// in pair order: their i belong to earlier threads): `ready(i)` before i's run, `addJ` for j.
template <class Fx, class Result, class Intake>
HEALDEM_INLINE void blockSum(const PairView& v, std::size_t k0, std::size_t k1, const std::int32_t* slot,
                             const Result* crossOut, Intake& intake, HealPhys& phys, std::size_t& last) {
    Vector3r f, ti = Vector3r::Zero(), tj = Vector3r::Zero();  // torques stay 0 without friction
    for (std::size_t k = k0; k < k1;) {
        const std::int32_t i = v.pairs[k].i;
        intake.ready(i);
        Vector3r fi = v.force[i], qi = Fx::friction ? v.torque[i] : Vector3r::Zero();
        const Vector3r xi = v.pos[i];  // a local: the force stores below cannot touch it
        for (; k < k1 && v.pairs[k].i == i; ++k) {
            if (slot && slot[k] >= 0) {
                const Result& r = crossOut[slot[k]];
                if (!r.touching) continue;
                fi += r.f;
                if (Fx::friction) qi += r.qi;
                continue;
            }
            const std::int32_t j = v.pairs[k].j;
            if (!pairForce<Fx>(v, k, xi, v.pos[j], v.vel[j], v.angVel[j], phys, last, f, ti, tj)) continue;
            fi += f;
            if (Fx::friction) qi += ti;
            intake.addJ(v, j, f, tj);
        }
        v.force[i] = fi;
        if (Fx::friction) v.torque[i] = qi;
    }
}

// Wait a moment for another thread to finish what this one needs next: spin at first (it is
// usually a matter of ns), then yield the core (more threads than cores).
HEALDEM_INLINE void relax(int spins) {
    if (spins > 2000) {
        std::this_thread::yield();
        return;
    }
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
}

// Wait until `published` reaches `need` (seen: the last value read, kept to spare the other
// core's cache line); the time spent waiting is added to `waited` [s].
HEALDEM_INLINE void await(const std::atomic<std::uint64_t>& published, std::uint64_t need, std::uint64_t& seen,
                          double& waited) {
    if (seen >= need) return;
    seen = published.load(std::memory_order_acquire);
    if (seen >= need) return;
    const double t0 = omp_get_wtime();
    for (int spins = 0; seen < need; ++spins) {
        relax(spins);
        seen = published.load(std::memory_order_acquire);
    }
    waited += omp_get_wtime() - t0;
}

// Several threads: the j sides of this thread's cross entries [e, end) (sorted by j), added to
// its particles' forces in entry order as their producers publish them. A particle whose entries
// are not all in yet cannot take other contributions: those are kept (Deferred, ordered by
// particle, then by arrival) and added right after its entries, so that the block need not wait
// for the producer (whose entries for the first particles of the block take it some µs).
template <class Fx>
struct CrossIntake {
    const std::int32_t* entryJ;
    const std::int32_t* owner;
    const CrossSideJ* out;
    const CrossProgress* progress;
    Vector3r *force, *torque;
    std::size_t e, end;
    std::uint64_t generation;
    std::uint64_t* seen;
    std::vector<Deferred>& later;  // a min-heap by (j, seq)
    double& waited;
    std::int32_t nextJ = -1;       // every particle below it has all its entries in
    std::uint32_t seq = 0;

    // All of i's entries in, and what was kept for it (waits for the producer if need be).
    HEALDEM_INLINE void ready(std::int32_t i) {
        if (i >= nextJ) take(i, true);
    }
    HEALDEM_INLINE void addJ(const PairView&, std::int32_t j, const Vector3r& f, const Vector3r& tj) {
        if (j >= nextJ && !take(j, false)) {
            later.push_back({j, seq++, f, tj});
            std::push_heap(later.begin(), later.end(), std::greater<Deferred>());
            return;
        }
        force[j] -= f;
        if (Fx::friction) torque[j] += tj;
    }
    void finish() { take(std::numeric_limits<std::int32_t>::max(), true); }

    // Take in the entries published so far (and, if `wait`, all up to particle q), then what was
    // kept for the particles now complete; true if q is complete.
    __attribute__((noinline)) bool take(std::int32_t q, bool wait) {
        for (; e < end; ++e) {
            const std::int32_t u = owner[e];
            const std::uint64_t need = generation << 32 | (e + 1);
            if (seen[u] < need) seen[u] = progress[u].done.load(std::memory_order_acquire);
            if (seen[u] < need) {
                if (!wait || entryJ[e] > q) break;
                await(progress[u].done, need, seen[u], waited);
            }
            force[entryJ[e]] -= out[e].f;
            if (Fx::friction) torque[entryJ[e]] -= out[e].minusQj;
        }
        nextJ = e < end ? entryJ[e] : std::numeric_limits<std::int32_t>::max();
        while (!later.empty() && later.front().j < nextJ) {
            const Deferred& d = later.front();
            force[d.j] -= d.f;
            if (Fx::friction) torque[d.j] += d.tj;
            std::pop_heap(later.begin(), later.end(), std::greater<Deferred>());
            later.pop_back();
        }
        return q < nextJ;
    }
};

// Several threads: compute this thread's cross entries (ascending), j's data from the halo as
// soon as j's owner has packed it, and publish them every 64 entries (each publication moves a
// cache line to the other core) and at the end.
template <class Fx>
HEALDEM_INLINE void produceEntries(const PairView& v, const std::vector<std::int32_t>& mine,
                                   const std::int32_t* entryPair, const std::int32_t* entryJOwner,
                                   const std::int32_t* entryHalo, const CrossHalo* halo, CrossSideI* outI,
                                   CrossSideJ* outJ, CrossProgress* progress, int t, std::uint64_t generation,
                                   std::size_t nEntries, std::uint64_t* seenPacked, double& waited,
                                   HealPhys& phys, std::size_t& last) {
    for (std::size_t n = 0; n < mine.size(); ++n) {
        const std::int32_t e = mine[n];
        const std::int32_t u = entryJOwner[e];
        const std::int32_t slot = entryHalo[e];
        await(progress[u].packed, generation << 32 | (slot + 1), seenPacked[u], waited);
        CrossSideI& r = outI[e];
        Vector3r qj;
        const CrossHalo& h = halo[slot];
        r.touching = pairForce<Fx>(v, entryPair[e], v.pos[v.pairs[entryPair[e]].i], h.pos, h.vel, h.angVel, phys,
                                   last, r.f, r.qi, qj);
        outJ[e].f = r.touching ? r.f : Vector3r::Zero();
        if (Fx::friction) outJ[e].minusQj = r.touching ? Vector3r(-qj) : Vector3r::Zero();
        if ((n & 63) == 63) progress[t].done.store(generation << 32 | (e + 1), std::memory_order_release);
    }
    progress[t].done.store(generation << 32 | nEntries, std::memory_order_release);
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
    // The pair loop takes δ* and the plastic slope of each pair from its own arrays and never
    // needs δf: a NaN makes any reader of the loop's constants that would want it fail loudly
    // instead of reading the value for a12 = 1.
    for (HealPhys& u : unitPhys_) u.deltaF = std::numeric_limits<Real>::quiet_NaN();
    refreshPairConstants(scene);
    crossed_.assign(scene.threads, 0);
    planTeam_ = 0;  // plan the threads' shares afresh in the first step
    recheck(scene);
    if (scene.placedByHand()) checkInitialOverlaps(scene);
}

void InteractionLoop::recheck(Scene& scene) {
    unitWallPhys_.resize(scene.walls.size() * nMat_);
    for (std::size_t w = 0; w < scene.walls.size(); ++w)
        for (std::size_t a = 0; a < nMat_; ++a)
            unitWallPhys_[w * nMat_ + a] = Ip2_HealMat_Wall_HealPhys::go(scene.materials[a], scene.walls[w], 1);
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
        kernel_ = kernels[fx.adhesion][fx.normalViscosity][tangential];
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
            for (int a = 0; a < 3; ++a) pairShift_[k][a] = c.shift[k].s[a] * scene.cell.size[a];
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

void InteractionLoop::planBlocks(Scene& scene) {
    // Thread t owns particles [share[t], share[t+1]) and computes the pairs whose i it owns: a
    // contiguous range of the pair list (sorted by i); a pair whose j a later thread owns is a cross
    // entry (see the header), whose j side its j's owner takes in. The shares balance the work:
    // each particle weighs the pairs it is i of, plus kIntakeWeight per cross entry it is j of
    // (packing the halo and taking the entry in; doc/engine.md "Threads and determinism"), the cross
    // entries being those of a first split by pairs alone; thread t gets the fraction_[t] of the
    // total weight (equal at first, then after the threads' measured speeds: rebalance).
    constexpr double kIntakeWeight = 2.0;
    const int team = scene.team();
    if (fraction_.size() != static_cast<std::size_t>(team)) fraction_.assign(team, 1.0 / team);
    const ContactStore& c = scene.contacts;
    const std::size_t n = scene.particles.size(), nPairs = c.size();
    std::vector<std::size_t>& share = scene.share;
    std::vector<double> weight(n, nPairs == 0 ? 1.0 : 0.0);
    for (const Pair& pr : c.pairs) weight[pr.i] += 1;
    std::vector<std::int32_t> ownerOf(n);
    auto split = [&] {
        double total = 0;
        for (double w : weight) total += w;
        share.assign(team + 1, n);
        share[0] = 0;
        double sum = 0, target = 0;
        std::size_t q = 0;
        for (int t = 1; t < team; ++t) {
            target += fraction_[t - 1] * total;
            for (; q < n && sum < target; ++q) sum += weight[q];
            share[t] = q;
        }
        for (int t = 0; t < team; ++t) std::fill(ownerOf.begin() + share[t], ownerOf.begin() + share[t + 1], t);
    };
    split();
    for (const Pair& pr : c.pairs)
        if (ownerOf[pr.i] != ownerOf[pr.j]) weight[pr.j] += kIntakeWeight;
    split();
    planWork_.assign(team, 0);
    for (int t = 0; t < team; ++t)
        for (std::size_t q = share[t]; q < share[t + 1]; ++q) planWork_[t] += weight[q];
    blockPair_.assign(team + 1, nPairs);
    for (int t = 0; t < team; ++t) {
        const Pair key{static_cast<std::int32_t>(share[t]), -1};
        blockPair_[t] = std::lower_bound(c.pairs.begin(), c.pairs.end(), key) - c.pairs.begin();
    }
    struct Entry {
        std::int32_t j, i, k;
        bool operator<(const Entry& o) const { return j < o.j || (j == o.j && i < o.i); }
    };
    std::vector<Entry> entries;
    for (std::size_t k = 0; k < nPairs; ++k)
        if (ownerOf[c.pairs[k].i] != ownerOf[c.pairs[k].j])
            entries.push_back({c.pairs[k].j, c.pairs[k].i, static_cast<std::int32_t>(k)});
    std::sort(entries.begin(), entries.end());
    const std::size_t nEntries = entries.size();
    crossSlot_.assign(nPairs, -1);
    entryPair_.resize(nEntries);
    entryJ_.resize(nEntries);
    entryOwner_.resize(nEntries);
    entryJOwner_.resize(nEntries);
    produce_.assign(team, {});
    for (std::size_t e = 0; e < nEntries; ++e) {
        entryPair_[e] = entries[e].k;
        entryJ_[e] = entries[e].j;
        entryOwner_[e] = ownerOf[entries[e].i];
        entryJOwner_[e] = ownerOf[entries[e].j];
        crossSlot_[entries[e].k] = static_cast<std::int32_t>(e);
        produce_[entryOwner_[e]].push_back(static_cast<std::int32_t>(e));
    }
    // One halo slot per distinct j (the entries are sorted by j), in order, so each thread's
    // slots are contiguous like its entries.
    entryHalo_.resize(nEntries);
    haloJ_.clear();
    for (std::size_t e = 0; e < nEntries; ++e) {
        if (haloJ_.empty() || haloJ_.back() != entryJ_[e]) haloJ_.push_back(entryJ_[e]);
        entryHalo_[e] = static_cast<std::int32_t>(haloJ_.size()) - 1;
    }
    haloFirst_.resize(team + 1);
    for (int t = 0; t <= team; ++t)
        haloFirst_[t] =
            std::lower_bound(haloJ_.begin(), haloJ_.end(), static_cast<std::int32_t>(share[t])) - haloJ_.begin();
    entryFirst_.resize(team + 1);
    for (int t = 0; t <= team; ++t)
        entryFirst_[t] =
            std::lower_bound(entryJ_.begin(), entryJ_.end(), static_cast<std::int32_t>(share[t])) - entryJ_.begin();
    crossI_.resize(nEntries);
    crossJ_.resize(nEntries);
    halo_.resize(haloJ_.size());
    // Fresh progress and generations together, so that no earlier step's progress looks current.
    progress_ = std::make_unique<CrossProgress[]>(team);
    lanes_.assign(team, Lane{0, 0, std::vector<std::uint64_t>(team, 0), std::vector<std::uint64_t>(team, 0), {}});
    if (meters_.size() != static_cast<std::size_t>(team)) meters_.assign(team, Meter());
    planVersion_ = c.version;
    planTeam_ = team;
}

void InteractionLoop::rebalance(Scene& scene) {
    // Each thread's speed (its planned work over the time it was busy, waits excluded), and the
    // work shares that would make them finish together; moved halfway there, and planned again
    // if that changes a share by more than 0.5 % (cores need not run at one speed).
    const int team = scene.team();
    std::vector<double> speed(team);
    double total = 0;
    for (int t = 0; t < team; ++t) {
        speed[t] = meters_[t].work / std::max(meters_[t].busy - meters_[t].waited, 1e-9);
        total += speed[t];
    }
    meters_.assign(team, Meter());
    ++rebalances_;
    // A floor of a tenth of an equal share, so that a thread left without work (speed 0) gets
    // some again.
    std::vector<double> f(team);
    double sum = 0;
    for (int t = 0; t < team; ++t) sum += f[t] = std::max(0.5 * fraction_[t] + 0.5 * speed[t] / total, 0.1 / team);
    double change = 0;
    for (int t = 0; t < team; ++t) {
        change = std::max(change, std::abs(f[t] / sum - fraction_[t]));
        fraction_[t] = f[t] / sum;
    }
    if (change > 0.005) planBlocks(scene);
}

template <class Fx>
void InteractionLoop::step(Scene& s) {
    Particles& p = s.particles;
    ContactStore& c = s.contacts;
    const int team = s.team();
    // Also plan afresh before the generations reach 2^32 (the progress counters hold them in 32 bits).
    if (pairVersion_ != c.version ||
        (team > 1 && (planVersion_ != c.version || planTeam_ != team || lanes_[s.rank()].generation >= kLastGeneration))) {
        const bool ok = s.serial([&] {
            if (pairVersion_ != c.version) refreshPairConstants(s);
            if (team > 1) planBlocks(s);
        });
        if (!ok) return;
    }
    const PairView v = makeView(s, pairDeltaStar_, pairSlope_, pairShift_, unitPhys_, nMat_);
    HealPhys phys{};
    std::size_t last = ~std::size_t(0);
    if (team == 1) {
        NoIntake<Fx> none;
        blockSum<Fx, CrossSideI>(v, 0, c.size(), nullptr, nullptr, none, phys, last);
        wallForces<Fx>(s);
        sumWallLoads(s);
        return;
    }
    const int t = s.rank();
    // Every kRebalanceEvery steps (counted across plans, alike on every thread).
    if (meters_[t].steps == kRebalanceEvery && !s.serial([&] { rebalance(s); })) return;
    const double started = omp_get_wtime();
    Lane& lane = lanes_[t];
    ++lane.generation;
    // 1. The halo: this thread's particles that are the j of cross entries, one slot each, in
    //    order, for their producers, which start on a slot as soon as it is published (no barrier).
    constexpr bool velocity = Fx::normalViscosity || Fx::friction;
    std::atomic<std::uint64_t>& packed = progress_[t].packed;
    for (std::size_t q = haloFirst_[t], end = haloFirst_[t + 1]; q < end; ++q) {
        const std::int32_t j = haloJ_[q];
        CrossHalo& h = halo_[q];
        h.pos = p.pos[j];
        if (velocity) h.vel = p.vel[j];
        if (Fx::friction) h.angVel = p.angVel[j];
        if ((q & 15) == 15) packed.store(lane.generation << 32 | (q + 1), std::memory_order_release);
    }
    packed.store(lane.generation << 32 | haloJ_.size(), std::memory_order_release);
    // 2. This thread's cross entries, published as they are done.
    produceEntries<Fx>(v, produce_[t], entryPair_.data(), entryJOwner_.data(), entryHalo_.data(), halo_.data(),
                       crossI_.data(), crossJ_.data(), progress_.get(), t, lane.generation, entryPair_.size(),
                       lane.seenPacked.data(), lane.waited, phys, last);
    // 3. Its block, taking in the j sides of the entries of its particles on the way.
    CrossIntake<Fx> intake{entryJ_.data(), entryOwner_.data(), crossJ_.data(), progress_.get(),
                           p.force.data(),  p.torque.data(),   entryFirst_[t],   entryFirst_[t + 1],
                           lane.generation, lane.seen.data(),  lane.later,         lane.waited};
    blockSum<Fx>(v, blockPair_[t], blockPair_[t + 1], crossSlot_.data(), crossI_.data(), intake, phys, last);
    intake.finish();
    wallForces<Fx>(s);
    Meter& meter = meters_[t];
    ++meter.steps;
    meter.work += planWork_[t];
    meter.busy += omp_get_wtime() - started;
    meter.waited += lane.waited;
    lane.waited = 0;
    if (s.walls.empty()) {
        if (t == 0) sumWallLoads(s);  // only the box edges: nothing to wait for
    } else {
        s.serial([&] { sumWallLoads(s); });
    }
}

template <class Fx>
void InteractionLoop::wallForces(Scene& s) {
    Particles& p = s.particles;
    const bool tang = Fx::friction && s.effects.friction;  // the general kernel may run without ξ storage
    constexpr bool velocity = Fx::normalViscosity || Fx::friction;
    const Scene::Range r = s.owned();
    for (std::size_t w = 0; w < s.walls.size(); ++w) {
        const Wall& wall = s.walls[w];
        WallContacts& wc = s.wallContacts[w];
        // The wall's Verlet list (Collider::buildNear), ascending: this thread's part of it.
        const auto first = std::lower_bound(wc.near.begin(), wc.near.end(), static_cast<std::int32_t>(r.begin));
        const auto last = std::lower_bound(first, wc.near.end(), static_cast<std::int32_t>(r.end));
        for (auto it = first; it != last; ++it) {
            const std::size_t i = static_cast<std::size_t>(*it);
            Real& load = wc.nearLoad[it - wc.near.begin()];
            load = 0;
            const Real inside = (p.pos[i][wall.axis] - wall.position) * wall.inwardSign();
            if (!(inside > 0)) crossed_[s.rank()] = 1;  // reported by sumWallLoads (a serial part)
            const Real gap = inside - p.radius[i];
            if (gap >= 0) {
                if (wc.deltaMax[i] != 0) {
                    wc.deltaMax[i] = 0;
                    if (tang) wc.xi[i].setZero();
                }
                continue;
            }
            ScGeom g{};
            Ig2_Wall_Sphere_ScGeom::go<velocity, Fx::friction>(wall, p.pos[i], p.radius[i], p.vel[i], p.angVel[i], g);
            const HealPhys phys =
                scaleToContact(unitWallPhys_[w * nMat_ + p.material[i]], wallContactSize(p.radius[i]));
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

void InteractionLoop::sumWallLoads(Scene& s) {
    for (char& c : crossed_)
        if (c) {
            c = 0;
            std::size_t i;
            std::string what;
            if (s.findUnstable(i, what)) s.unstable(i, what);
        }
    // Loads in particle order over each wall's Verlet list (deterministic: the particles off the
    // list touch nothing), areas from the current box.
    for (std::size_t w = 0; w < s.walls.size(); ++w) {
        Wall& wall = s.walls[w];
        const WallContacts& wc = s.wallContacts[w];
        Real sum = 0;
        int count = 0;
        for (std::size_t k = 0; k < wc.near.size(); ++k) {
            sum += wc.nearLoad[k];
            count += wc.deltaMax[wc.near[k]] > 0;
        }
        wall.load = sum;
        wall.loadPosition = wall.position;
        wall.contacts = count;
        wall.area = s.boxLength((wall.axis + 1) % 3) * s.boxLength((wall.axis + 2) % 3);
    }
    for (int a = 0; a < 3; ++a) s.boxAtForces[a] = s.boxLength(a);
}

void InteractionLoop::save(StateWriter& w) const {
    w.integer("interaction_loop.general_kernel", generalKernel);
    w.integer("interaction_loop.wall_geometry", wallGeometry);
    w.integer("interaction_loop.adopt_overlaps", adoptOverlaps);
}
void InteractionLoop::load(StateReader& r) {
    generalKernel = r.integer("interaction_loop.general_kernel") != 0;
    wallGeometry = r.integer("interaction_loop.wall_geometry") != 0;
    adoptOverlaps = r.integer("interaction_loop.adopt_overlaps") != 0;
}

}  // namespace healdem

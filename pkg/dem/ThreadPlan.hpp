// ThreadPlan: how the InteractionLoop shares its pairs among threads without changing a number
// (doc/threads.md "Threads and determinism").
//
// Thread t owns the particles [share[t], share[t+1]) (Scene::share; the run keeps them in spatial
// order, so a share is a compact region) and computes the pairs whose i it owns: a contiguous
// block of the sorted pair list. A pair whose j a later thread owns is a cross entry: i's owner
// computes it first, in the order (j, i) in which j's owner needs it, from j's data packed by j's
// owner into a halo, and hands j's side over through a record, published as it goes. j's owner,
// summing its block, adds the j sides of a particle's entries before any other contribution to
// it (CrossIntake), so every particle receives the same additions in the same order as with one
// thread. The shares balance the work and follow the threads' measured speeds (rebalance); they
// are made at a run's first plan and at a rebalance, and a new pair list keeps them.
#pragma once
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <vector>

#include "../core/Math.hpp"
#include "../core/Particles.hpp"

namespace healdem {

class Scene;

// What a cross entry leaves: i's side for i's owner, j's side for j's owner. j's side is added as
// force[j] -= f, torque[j] -= minusQj: subtracting +0 changes no number (not even -0), so an entry
// that does not touch hands over zeros and needs no flag, and x - (-q) is exactly x + q, the
// one-thread addition.
struct CrossSideI {
    Vector3r f, qi;
    bool touching;
};
struct CrossSideJ {
    Vector3r f, minusQj;
};
struct CrossHalo {
    Vector3r pos, vel, angVel;  // j's, packed by j's owner for i's owner
};
// What a thread has published this step, each as generation << 32 | bound: of the cross entries
// it computes, those below `done` are done; of the halo slots it packs, those below `packed`.
struct alignas(64) CrossProgress {
    std::atomic<std::uint64_t> done{0}, packed{0};
};
// A j side that arrived before the entries of its particle (CrossIntake).
struct Deferred {
    std::int32_t j;
    std::uint32_t seq;
    Vector3r f, tj;
    bool operator>(const Deferred& o) const { return j > o.j || (j == o.j && seq > o.seq); }
};

// Wait until `published` reaches `need` (seen: the last value read, which spares the other core's
// cache line); the seconds waited are added to `waited`. Spins a bounded while, then yields the
// core (doc/performance.md "Tuning constants"). The test inline, the waiting out of line: a call
// at every cross entry would make the pair loop around it spill and reload its vector registers.
void awaitPublished(const std::atomic<std::uint64_t>& published, std::uint64_t need, std::uint64_t& seen,
                    double& waited);
HEALDEM_INLINE void await(const std::atomic<std::uint64_t>& published, std::uint64_t need, std::uint64_t& seen,
                          double& waited) {
    if (seen < need) awaitPublished(published, need, seen, waited);
}

// The j sides of a thread's cross entries, added to its particles in entry order as their
// producers publish them. A particle whose entries are not all in yet takes no other contribution:
// those are kept (ordered by particle, then arrival) and added right after its entries, so that the
// block never waits for entries it does not need yet.
template <bool friction>
struct CrossIntake {
    const std::int32_t *entryJ, *owner;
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

    // Before i's first contribution: all of i's entries in (waiting for them if need be).
    HEALDEM_INLINE void ready(std::int32_t i) {
        if (i >= nextJ) take(i, true);
    }
    HEALDEM_INLINE void addJ(std::int32_t j, const Vector3r& f, const Vector3r& tj) {
        if (j >= nextJ && !take(j, false)) {
            later.push_back({j, seq++, f, tj});
            std::push_heap(later.begin(), later.end(), std::greater<Deferred>());
            return;
        }
        force[j] -= f;
        if (friction) torque[j] += tj;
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
            if (friction) torque[entryJ[e]] -= out[e].minusQj;
        }
        nextJ = e < end ? entryJ[e] : std::numeric_limits<std::int32_t>::max();
        while (!later.empty() && later.front().j < nextJ) {
            const Deferred& d = later.front();
            force[d.j] -= d.f;
            if (friction) torque[d.j] += d.tj;
            std::pop_heap(later.begin(), later.end(), std::greater<Deferred>());
            later.pop_back();
        }
        return q < nextJ;
    }
};

class ThreadPlan {
public:
    // Whether make() must run first: the pair list or the team changed, or the generations are
    // about to overflow the 32 bits the progress counters hold them in.
    bool stale(const Scene& s, std::uint64_t pairVersion) const;
    void make(Scene& s, std::uint64_t pairVersion);  // shares and cross entries, in a serial part
    void invalidate() { team_ = 0; }                 // plan afresh at the next step (a run starts)
    // A new pair list planned by the threads together, the shares kept (while holds()): each
    // thread counts (its block's cross entries), one orders (serially), each places; only thread t
    // reads what place(t) writes in the step that follows, so no barrier comes after it.
    bool holds(const Scene& s) const;
    void count(const Scene& s, int t);
    void order(const Scene& s, std::uint64_t pairVersion);  // in a serial part
    void place(const Scene& s, int t);
    // The shares checked against the measured speeds every kRebalanceEvery steps, counted across
    // the plans that rebuilds make (the same count on every thread).
    bool rebalanceDue(int t) const;
    void rebalance(Scene& s);  // in a serial part
    long rebalances() const { return rebalances_; }

    // One step of thread t: begin, pack (its halo slots), produce (its cross entries, through
    // pair(k, halo, f, qi, qj) -> touching), sum its block [blockBegin, blockEnd) with intake(),
    // end. `velocity`/`spin`: whether the pair kernel reads j's velocity and spin.
    void begin(int t);
    template <bool velocity, bool spin>
    void pack(int t, const Particles& p);
    template <class PairFn>
    HEALDEM_INLINE void produce(int t, PairFn&& pair);
    template <bool friction>
    CrossIntake<friction> intake(int t, Vector3r* force, Vector3r* torque) {
        Lane& l = lanes_[t];
        return {entryJ_.data(), entryOwner_.data(), crossJ_.data(), progress_.get(), force, torque,
                entryFirst_[t], entryFirst_[t + 1], l.generation, l.seen.data(), l.later, l.waited};
    }
    void end(int t);
    std::size_t blockBegin(int t) const { return blockPair_[t]; }
    std::size_t blockEnd(int t) const { return blockPair_[t + 1]; }
    const std::int32_t* crossSlot() const { return crossSlot_.data(); }  // per pair: its entry, or -1
    const CrossSideI* crossI() const { return crossI_.data(); }          // per entry: i's side

private:
    struct alignas(64) Lane {
        std::uint64_t generation = 0;          // steps since make() (the same on all threads)
        double started = 0, waited = 0;        // this step's start [s] and seconds waited
        std::vector<std::uint64_t> seen;       // the last `done` read from each thread
        std::vector<std::uint64_t> seenPacked; // the last `packed` read from each thread
        std::vector<Deferred> later;           // j sides kept until their particle's entries are in
    };
    // What a thread did since the last rebalance, across plans: steps, planned work done,
    // seconds in the loop, and of them waiting.
    struct alignas(64) Meter {
        std::uint64_t steps = 0;
        double work = 0, busy = 0, waited = 0;
    };
    int team_ = 0;
    std::uint64_t version_ = ~std::uint64_t(0);
    long rebalances_ = 0;
    std::vector<double> fraction_;           // per thread: its target share of the work
    std::vector<double> work_;               // per thread: its work (pair weights) in the plan
    std::vector<Meter> meters_;
    std::vector<std::size_t> blockPair_;     // first pair of each thread's block (+ end)
    std::vector<std::int32_t> crossSlot_;
    // Cross entries e, sorted by (j, i): the order in which j's owner adds their j sides.
    std::vector<std::int32_t> entryPair_, entryJ_;
    std::vector<std::int32_t> entryOwner_;   // the thread that computes it (owner of i)
    std::vector<std::int32_t> entryJOwner_;  // the thread that packs its halo slot and adds its j side
    std::vector<std::int32_t> entryHalo_;    // its halo slot (one per distinct j)
    std::vector<std::int32_t> haloJ_;        // per halo slot: its particle
    std::vector<std::size_t> haloFirst_;     // per thread: the slots it packs [first[t], first[t+1])
    std::vector<std::size_t> entryFirst_;    // per thread: its entries as j's owner
    std::vector<std::vector<std::int32_t>> produce_;  // per thread: the entries it computes, ascending
    std::vector<double> weight_;             // split()'s scratch, per particle (kept: no allocation per plan)
    std::vector<std::int32_t> ownerOf_;
    // Per (thread, particle), [t * n + j]: the cross entries of j in t's block (count), then the
    // place of the next one (order, place).
    std::vector<std::int32_t> crossCount_;
    std::vector<std::size_t> produced_, produceAt_;  // per thread: its cross entries (count), placed so far (order)
    std::vector<CrossSideI> crossI_;
    std::vector<CrossSideJ> crossJ_;
    std::vector<CrossHalo> halo_;
    std::unique_ptr<CrossProgress[]> progress_;
    std::vector<Lane> lanes_;
    void split(Scene& s);  // the shares (Scene::share) after the pairs and fraction_
};

template <bool velocity, bool spin>
void ThreadPlan::pack(int t, const Particles& p) {
    // In order, published every 16 slots: a producer starts on a slot as soon as it is packed.
    const std::uint64_t gen = lanes_[t].generation;
    std::atomic<std::uint64_t>& packed = progress_[t].packed;
    for (std::size_t q = haloFirst_[t], end = haloFirst_[t + 1]; q < end; ++q) {
        const std::int32_t j = haloJ_[q];
        CrossHalo& h = halo_[q];
        h.pos = p.pos[j];
        if (velocity) h.vel = p.vel[j];
        if (spin) h.angVel = p.angVel[j];
        if ((q & 15) == 15) packed.store(gen << 32 | (q + 1), std::memory_order_release);
    }
    packed.store(gen << 32 | haloJ_.size(), std::memory_order_release);
}

template <class PairFn>
HEALDEM_INLINE void ThreadPlan::produce(int t, PairFn&& pair) {
    // Ascending, j's data from the halo once packed, published every 64 entries (each publication
    // moves a cache line to the other core and back) and at the end.
    Lane& l = lanes_[t];
    const std::uint64_t gen = l.generation;
    const std::vector<std::int32_t>& mine = produce_[t];
    for (std::size_t n = 0; n < mine.size(); ++n) {
        const std::int32_t e = mine[n];
        const std::int32_t u = entryJOwner_[e], slot = entryHalo_[e];
        await(progress_[u].packed, gen << 32 | (slot + 1), l.seenPacked[u], l.waited);
        CrossSideI& r = crossI_[e];
        Vector3r qj = Vector3r::Zero();  // stays 0 without friction
        r.touching = pair(entryPair_[e], halo_[slot], r.f, r.qi, qj);
        crossJ_[e].f = r.touching ? r.f : Vector3r::Zero();
        crossJ_[e].minusQj = r.touching ? Vector3r(-qj) : Vector3r::Zero();
        if ((n & 63) == 63) progress_[t].done.store(gen << 32 | (e + 1), std::memory_order_release);
    }
    progress_[t].done.store(gen << 32 | entryPair_.size(), std::memory_order_release);
}

}  // namespace healdem

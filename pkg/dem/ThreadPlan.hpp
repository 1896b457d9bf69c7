// ThreadPlan: how the InteractionLoop shares its pairs among threads without changing a number
// (doc/threads.md "Threads and determinism").
//
// Thread t owns the particles [share[t], share[t+1]) (Scene::share; the run keeps them in spatial
// order, so a share is a compact region) and computes the pairs whose i it owns: a contiguous
// block of the sorted pair list. A pair whose j a later thread owns is a cross entry, and both
// owners compute it, each for its own side: i's owner in its block, reading j's position and
// velocities from a halo packed by j's owner; j's owner before its block, reading i's from the
// halo i's owner packs, with a copy of the pair's history that only it keeps (the same inputs
// give the same history on both sides, so nothing but the halo crosses the cores). j's owner adds
// the j sides of its entries, ordered (j, i), before any other contribution to its particles, so
// every particle receives the same additions in the same order as with one thread. The shares
// balance the work and follow the threads' measured speeds (rebalance); they are made at a run's
// first plan and at a rebalance, and a new pair list keeps them.
#pragma once
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

#include "../core/Await.hpp"
#include "../core/ContactStore.hpp"
#include "../core/Math.hpp"
#include "../core/Particles.hpp"

namespace healdem {

class Scene;

struct CrossHalo {
    Vector3r pos, vel, angVel;  // a particle's, packed by its owner for the other threads
};
// A cross pair of a thread's block: the pair and j's halo slot.
struct CrossPair {
    std::int32_t pair, slot;
};
// The halo slots a thread has packed this step, as generation << 32 | bound.
struct alignas(64) HaloProgress {
    std::atomic<std::uint64_t> packed{0};
};

class ThreadPlan {
public:
    // Whether make() must run first: the pair list or the team changed, or the generations are
    // about to overflow the 32 bits the progress counters hold them in.
    bool stale(const Scene& s, std::uint64_t pairVersion) const;
    void make(Scene& s, std::uint64_t pairVersion);  // shares, cross entries, halo, in a serial part
    void invalidate() { team_ = 0; }                 // plan afresh at the next step (a run starts)
    // A new pair list planned while the shares hold (holds()): each thread counts the cross pairs
    // of its block, then one thread orders and places them all (serially: linear in the particles
    // and the pairs).
    bool holds(const Scene& s) const;
    void count(const Scene& s, int t);
    void order(const Scene& s, std::uint64_t pairVersion);  // in a serial part
    // The shares checked against the measured speeds every kRebalanceEvery steps, counted across
    // the plans that rebuilds make (the same count on every thread).
    bool rebalanceDue(int t) const;
    void rebalance(Scene& s);  // in a serial part
    long rebalances() const { return rebalances_; }
    std::uint64_t plans() const { return plans_; }  // cross entries planned so far (make, order)

    // One step of thread t: begin, pack (its halo slots), pull (the other threads' slots, copied
    // into its lane as they are published), its cross entries as j's owner [entryBegin, entryEnd)
    // with i's data from slot entryHaloI(e), its block [blockBegin, blockEnd) with the j data of
    // its cross pairs [crossBegin, crossEnd) (in pair order) from their slots, end.
    // `velocity`/`spin`: whether the pair kernel reads velocities, spins.
    void begin(int t);
    template <bool velocity, bool spin>
    void pack(int t, const Particles& p);
    // The other threads' slots copied in, as they are packed, then their cache lines given back
    // (flushed: the owner's next pack writes them without taking them from this core, 2 µs a
    // step less on the 2-core VM, benchmarks/log.md 2026-12-22 (p)). Only pull waits
    // (awaitPublished), before the pair loops: a call inside them would make them spill and
    // reload their vector registers.
    template <bool velocity, bool spin>
    void pull(int t);
    const CrossHalo* halo(int t) const { return lanes_[t].halo.data(); }  // thread t's copy of every slot
    void end(int t);
    std::size_t blockBegin(int t) const { return blockPair_[t]; }
    std::size_t blockEnd(int t) const { return blockPair_[t + 1]; }
    const CrossPair* crossBegin(int t) const { return blockCross_.data() + crossFirst_[t]; }
    const CrossPair* crossEnd(int t) const { return blockCross_.data() + crossFirst_[t + 1]; }
    std::size_t entryBegin(int t) const { return entryFirst_[t]; }
    std::size_t entryEnd(int t) const { return entryFirst_[t + 1]; }
    std::size_t entries() const { return entryPair_.size(); }
    std::int32_t entryPair(std::size_t e) const { return entryPair_[e]; }  // the pair it mirrors
    const Pair* entryPairs() const { return entryPairs_.data(); }          // per entry: its (i, j)
    const std::int32_t* entryHaloI() const { return entryHaloI_.data(); }

private:
    struct alignas(64) Lane {
        std::uint64_t generation = 0;     // steps since make() (the same on all threads)
        double started = 0, waited = 0;   // this step's start [s] and seconds waited
        std::vector<std::uint64_t> seen;  // the last `packed` read from each thread
        std::vector<CrossHalo> halo;      // the other threads' slots, copied (pull)
    };
    // What a thread did since the last rebalance, across plans: steps, planned work done,
    // seconds in the loop, and of them waiting.
    struct alignas(64) Meter {
        std::uint64_t steps = 0;
        double work = 0, busy = 0, waited = 0;
    };
    int team_ = 0;
    std::uint64_t version_ = ~std::uint64_t(0), plans_ = 0;
    long rebalances_ = 0;
    std::vector<double> fraction_;         // per thread: its target share of the work
    std::vector<double> work_;             // per thread: its work (pair weights) in the plan
    std::vector<Meter> meters_;
    std::vector<std::size_t> blockPair_;   // first pair of each thread's block (+ end)
    // The blocks' cross pairs in pair order, thread t's [crossFirst_[t], crossFirst_[t + 1]): the
    // pair loops compare their index with the next one's (a slot loaded for every pair to tell
    // cost 7 % a pair, benchmarks/log.md 2026-12-24).
    std::vector<CrossPair> blockCross_;
    std::vector<std::size_t> crossFirst_;
    // Cross entries e, sorted by (j, i): the order in which j's owner adds their j sides; each
    // thread's as j's owner are [entryFirst_[t], entryFirst_[t + 1]).
    std::vector<std::int32_t> entryPair_, entryHaloI_;
    std::vector<Pair> entryPairs_;
    std::vector<std::size_t> entryFirst_;
    // Halo slots: one per particle that is i or j of a cross pair, each thread's contiguous and
    // ascending, [haloFirst_[t], haloFirst_[t + 1]).
    std::vector<std::int32_t> haloParticle_, slotOf_;  // slotOf_: per particle, or -1
    std::vector<std::size_t> haloFirst_;
    std::vector<char> crossI_;            // per particle: i of a cross pair (count)
    std::vector<double> weight_;          // split()'s scratch, per particle (kept: no allocation per plan)
    std::vector<std::int32_t> ownerOf_;
    // Per (thread, particle), [t * n + j]: the cross pairs of j in t's block (count), then the
    // place of the next one (order).
    std::vector<std::int32_t> crossCount_;
    std::vector<CrossHalo> halo_;          // each thread's slots, packed by it
    std::unique_ptr<HaloProgress[]> progress_;
    std::vector<Lane> lanes_;
    void split(Scene& s);  // the shares (Scene::share) after the pairs and fraction_
};

// Flushes the cache lines of [from, to) out of this core's caches (a hint: nothing changes but
// where the lines are; without CLFLUSHOPT, CLFLUSH, which orders more, off x86 nothing).
inline void giveBack(const CrossHalo* from, const CrossHalo* to) {
#if defined(__x86_64__) || defined(__i386__)
    const std::uintptr_t line = 64;
    for (std::uintptr_t a = reinterpret_cast<std::uintptr_t>(from) & ~(line - 1); a < reinterpret_cast<std::uintptr_t>(to);
         a += line) {
#if defined(__CLFLUSHOPT__)
        _mm_clflushopt(reinterpret_cast<void*>(a));
#else
        _mm_clflush(reinterpret_cast<const void*>(a));
#endif
    }
#else
    (void)from, (void)to;
#endif
}

template <bool velocity, bool spin>
void ThreadPlan::pack(int t, const Particles& p) {
    // In order, published every 16 slots: another thread starts on a slot as soon as it is packed.
    const std::uint64_t gen = lanes_[t].generation;
    std::atomic<std::uint64_t>& packed = progress_[t].packed;
    for (std::size_t q = haloFirst_[t], end = haloFirst_[t + 1]; q < end; ++q) {
        const std::int32_t i = haloParticle_[q];
        CrossHalo& h = halo_[q];
        h.pos = p.pos[i];
        if (velocity) h.vel = p.vel[i];
        if (spin) h.angVel = p.angVel[i];
        if ((q & 15) == 15) packed.store(gen << 32 | (q + 1), std::memory_order_release);
    }
    packed.store(gen << 32 | haloParticle_.size(), std::memory_order_release);
}

template <bool velocity, bool spin>
void ThreadPlan::pull(int t) {
    // Streamed in slot order, 16 at a time as they are published: the pair loops then read the
    // slots at random from this core's cache, not from the other core's.
    Lane& l = lanes_[t];
    const std::uint64_t gen = l.generation;
    for (int u = 0; u < team_; ++u) {
        if (u == t) continue;
        for (std::size_t q = haloFirst_[u], end = haloFirst_[u + 1]; q < end;) {
            const std::size_t upTo = std::min(end, (q | 15) + 1);
            const std::uint64_t need = gen << 32 | upTo;
            if (l.seen[u] < need) awaitPublished(progress_[u].packed, need, l.seen[u], l.waited);
            for (; q < upTo; ++q) {
                l.halo[q].pos = halo_[q].pos;
                if (velocity) l.halo[q].vel = halo_[q].vel;
                if (spin) l.halo[q].angVel = halo_[q].angVel;
            }
        }
        // Once u's slots are all copied: a line flushed at the end of each group of 16 could
        // still hold slots of the next group, which u may not have written yet.
        giveBack(halo_.data() + haloFirst_[u], halo_.data() + haloFirst_[u + 1]);
    }
}

}  // namespace healdem

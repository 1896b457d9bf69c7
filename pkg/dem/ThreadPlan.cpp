#include "ThreadPlan.hpp"

#include <cmath>
#include <thread>

#include <omp.h>

#include "../core/Scene.hpp"

namespace healdem {

namespace {
// Tuning (doc/performance.md "Two threads"): the shares are checked against the measured speeds
// every kRebalanceEvery steps; a particle weighs the pairs it is i of plus kIntakeWeight per
// cross entry it is j of (packing its halo slot and taking the entry in); a waiting thread
// spins kSpins pause instructions before it yields the core at every look.
constexpr std::uint64_t kRebalanceEvery = 256;
constexpr double kIntakeWeight = 2.0;
constexpr int kSpins = 2000;
constexpr std::uint64_t kLastGeneration = (std::uint64_t(1) << 32) - 1;
}  // namespace

void await(const std::atomic<std::uint64_t>& published, std::uint64_t need, std::uint64_t& seen, double& waited) {
    if (seen >= need) return;
    seen = published.load(std::memory_order_acquire);
    if (seen >= need) return;
    const double t0 = omp_get_wtime();
    for (int spins = 0; seen < need; ++spins) {
        if (spins < kSpins) {
#if defined(__x86_64__) || defined(__i386__)
            __builtin_ia32_pause();
#endif
        } else {
            std::this_thread::yield();
        }
        seen = published.load(std::memory_order_acquire);
    }
    waited += omp_get_wtime() - t0;
}

bool ThreadPlan::stale(const Scene& s, std::uint64_t pairVersion) const {
    return version_ != pairVersion || team_ != s.team() || lanes_[s.rank()].generation >= kLastGeneration;
}

void ThreadPlan::make(Scene& s, std::uint64_t pairVersion) {
    // Thread t gets the fraction_[t] of the total weight (equal at first, then after the measured
    // speeds); the cross entries that weigh in are those of a first split by pairs alone.
    const int team = s.team();
    if (fraction_.size() != static_cast<std::size_t>(team)) fraction_.assign(team, 1.0 / team);
    const std::vector<Pair>& pairs = s.contacts.pairs;
    const std::size_t n = s.particles.size(), nPairs = pairs.size();
    std::vector<std::size_t>& share = s.share;
    std::vector<double>& weight = weight_;
    weight.assign(n, nPairs == 0 ? 1.0 : 0.0);
    for (const Pair& pr : pairs) weight[pr.i] += 1;
    std::vector<std::int32_t>& ownerOf = ownerOf_;
    ownerOf.resize(n);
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
    for (const Pair& pr : pairs)
        if (ownerOf[pr.i] != ownerOf[pr.j]) weight[pr.j] += kIntakeWeight;
    split();
    work_.assign(team, 0);
    for (int t = 0; t < team; ++t)
        for (std::size_t q = share[t]; q < share[t + 1]; ++q) work_[t] += weight[q];
    blockPair_.assign(team + 1, nPairs);
    for (int t = 0; t < team; ++t) blockPair_[t] = s.contacts.firstPairOf(share[t]);
    // The cross entries in (j, i) order: counted by j, then placed in pair order (by i).
    std::vector<std::int32_t>& firstOfJ = firstOfJ_;
    firstOfJ.assign(n + 1, 0);
    for (const Pair& pr : pairs)
        if (ownerOf[pr.i] != ownerOf[pr.j]) ++firstOfJ[pr.j + 1];
    for (std::size_t j = 0; j < n; ++j) firstOfJ[j + 1] += firstOfJ[j];
    const std::size_t nEntries = static_cast<std::size_t>(firstOfJ[n]);
    crossSlot_.resize(nPairs);
    entryPair_.resize(nEntries);
    entryJ_.resize(nEntries);
    entryOwner_.resize(nEntries);
    entryJOwner_.resize(nEntries);
    for (std::size_t k = 0; k < nPairs; ++k) {
        const Pair& pr = pairs[k];
        crossSlot_[k] = -1;
        if (ownerOf[pr.i] == ownerOf[pr.j]) continue;
        const std::int32_t e = firstOfJ[pr.j]++;
        entryPair_[e] = static_cast<std::int32_t>(k);
        entryJ_[e] = pr.j;
        entryOwner_[e] = ownerOf[pr.i];
        entryJOwner_[e] = ownerOf[pr.j];
        crossSlot_[k] = e;
    }
    produce_.resize(team);
    for (std::vector<std::int32_t>& mine : produce_) mine.clear();
    for (std::size_t e = 0; e < nEntries; ++e) produce_[entryOwner_[e]].push_back(static_cast<std::int32_t>(e));
    // One halo slot per distinct j (the entries are sorted by j), so each thread's slots are
    // contiguous like its entries.
    entryHalo_.resize(nEntries);
    haloJ_.clear();
    for (std::size_t e = 0; e < nEntries; ++e) {
        if (haloJ_.empty() || haloJ_.back() != entryJ_[e]) haloJ_.push_back(entryJ_[e]);
        entryHalo_[e] = static_cast<std::int32_t>(haloJ_.size()) - 1;
    }
    haloFirst_.resize(team + 1);
    entryFirst_.resize(team + 1);
    for (int t = 0; t <= team; ++t) {
        const auto first = static_cast<std::int32_t>(share[t]);
        haloFirst_[t] = std::lower_bound(haloJ_.begin(), haloJ_.end(), first) - haloJ_.begin();
        entryFirst_[t] = std::lower_bound(entryJ_.begin(), entryJ_.end(), first) - entryJ_.begin();
    }
    crossI_.resize(nEntries);
    crossJ_.resize(nEntries);
    halo_.resize(haloJ_.size());
    // Fresh progress and generations together, so that no earlier step's progress looks current.
    progress_ = std::make_unique<CrossProgress[]>(team);
    lanes_.assign(team, Lane{0, 0, 0, std::vector<std::uint64_t>(team, 0), std::vector<std::uint64_t>(team, 0), {}});
    if (meters_.size() != static_cast<std::size_t>(team)) meters_.assign(team, Meter());
    version_ = pairVersion;
    team_ = team;
}

bool ThreadPlan::rebalanceDue(int t) const { return meters_[t].steps == kRebalanceEvery; }

void ThreadPlan::rebalance(Scene& s) {
    // Each thread's speed (its planned work over the time it was busy, waits excluded) and the
    // shares that would make them finish together; moved halfway there, and planned again if that
    // changes a share by more than 0.5 % (the cores need not run at one speed).
    const int team = s.team();
    std::vector<double> speed(team);
    double total = 0;
    for (int t = 0; t < team; ++t) {
        speed[t] = meters_[t].work / std::max(meters_[t].busy - meters_[t].waited, 1e-9);
        total += speed[t];
    }
    meters_.assign(team, Meter());
    ++rebalances_;
    // A floor of a tenth of an equal share, so that a thread left without work (speed 0) gets some again.
    std::vector<double> f(team);
    double sum = 0;
    for (int t = 0; t < team; ++t) sum += f[t] = std::max(0.5 * fraction_[t] + 0.5 * speed[t] / total, 0.1 / team);
    double change = 0;
    for (int t = 0; t < team; ++t) {
        change = std::max(change, std::abs(f[t] / sum - fraction_[t]));
        fraction_[t] = f[t] / sum;
    }
    if (change > 0.005) make(s, version_);
}

void ThreadPlan::begin(int t) {
    Lane& l = lanes_[t];
    l.started = omp_get_wtime();
    ++l.generation;
}

void ThreadPlan::end(int t) {
    Lane& l = lanes_[t];
    Meter& m = meters_[t];
    ++m.steps;
    m.work += work_[t];
    m.busy += omp_get_wtime() - l.started;
    m.waited += l.waited;
    l.waited = 0;
}

}  // namespace healdem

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

void ThreadPlan::split(Scene& s) {
    // Thread t gets the fraction_[t] of the total weight (equal at first, then after the measured
    // speeds); the cross entries that weigh in are those of a first split by pairs alone.
    const int team = s.team();
    if (fraction_.size() != static_cast<std::size_t>(team)) fraction_.assign(team, 1.0 / team);
    const std::vector<Pair>& pairs = s.contacts.pairs;
    const std::size_t n = s.particles.size();
    std::vector<std::size_t>& share = s.share;
    std::vector<double>& weight = weight_;
    weight.assign(n, pairs.empty() ? 1.0 : 0.0);
    for (const Pair& pr : pairs) weight[pr.i] += 1;
    std::vector<std::int32_t>& ownerOf = ownerOf_;
    ownerOf.resize(n);
    auto once = [&] {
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
    once();
    for (const Pair& pr : pairs)
        if (ownerOf[pr.i] != ownerOf[pr.j]) weight[pr.j] += kIntakeWeight;
    once();
}

void ThreadPlan::make(Scene& s, std::uint64_t pairVersion) {
    const int team = s.team();
    split(s);
    blockPair_.resize(team + 1);
    crossCount_.resize(static_cast<std::size_t>(team) * s.particles.size());
    for (int t = 0; t < team; ++t) count(s, t);
    order(s, pairVersion);
    for (int t = 0; t < team; ++t) place(s, t);
}

bool ThreadPlan::holds(const Scene& s) const {
    return team_ == s.team() && lanes_[s.rank()].generation < kLastGeneration;
}

void ThreadPlan::count(const Scene& s, int t) {
    // The pairs sorted by i are oriented i < j: a pair of t's block is a cross entry when its j
    // lies beyond t's share (a later thread's).
    const std::vector<Pair>& pairs = s.contacts.pairs;
    const std::size_t n = s.particles.size();
    const auto beyond = static_cast<std::int32_t>(s.share[t + 1]);
    const std::size_t k0 = s.contacts.firstPairOf(s.share[t]), k1 = s.contacts.firstPairOf(s.share[t + 1]);
    blockPair_[t] = k0;
    std::int32_t* count = crossCount_.data() + t * n;
    std::fill(count + beyond, count + n, 0);
    for (std::size_t k = k0; k < k1; ++k)
        if (pairs[k].j >= beyond) ++count[pairs[k].j];
}

void ThreadPlan::order(const Scene& s, std::uint64_t pairVersion) {
    // The cross entries in (j, i) order, the order in which j's owner adds their j sides: j by j,
    // and for one j thread by thread (an earlier thread's i are the smaller); the counts turned
    // into places. One halo slot per distinct j, so each thread's slots are contiguous like its
    // entries. (Thread 0 is j's owner of none: j > i.)
    const int team = s.team();
    const std::size_t n = s.particles.size(), nPairs = s.contacts.size();
    const std::vector<std::size_t>& share = s.share;
    blockPair_[team] = nPairs;
    entryJ_.clear();
    entryOwner_.clear();
    entryJOwner_.clear();
    entryHalo_.clear();
    haloJ_.clear();
    produce_.resize(team);
    for (std::vector<std::int32_t>& mine : produce_) mine.clear();
    entryFirst_.assign(team + 1, 0);
    haloFirst_.assign(team + 1, 0);
    for (int u = 1; u < team; ++u) {
        entryFirst_[u] = entryJ_.size();
        haloFirst_[u] = haloJ_.size();
        for (std::size_t j = share[u]; j < share[u + 1]; ++j) {
            const std::size_t before = entryJ_.size();
            const auto slot = static_cast<std::int32_t>(haloJ_.size());
            for (int t = 0; t < u; ++t) {
                std::int32_t& c = crossCount_[t * n + j];
                const std::int32_t k = c;
                c = static_cast<std::int32_t>(entryJ_.size());
                for (std::int32_t q = 0; q < k; ++q) {
                    produce_[t].push_back(static_cast<std::int32_t>(entryJ_.size()));
                    entryJ_.push_back(static_cast<std::int32_t>(j));
                    entryOwner_.push_back(t);
                    entryJOwner_.push_back(u);
                    entryHalo_.push_back(slot);
                }
            }
            if (entryJ_.size() > before) haloJ_.push_back(static_cast<std::int32_t>(j));
        }
    }
    const std::size_t nEntries = entryJ_.size();
    entryFirst_[team] = nEntries;
    haloFirst_[team] = haloJ_.size();
    entryPair_.resize(nEntries);
    crossSlot_.resize(nPairs);
    crossI_.resize(nEntries);
    crossJ_.resize(nEntries);
    halo_.resize(haloJ_.size());
    // The work planned per thread, the weights of split(): its pairs, kIntakeWeight per entry it
    // takes in (and a particle each while there are no pairs).
    work_.assign(team, 0);
    for (int t = 0; t < team; ++t)
        work_[t] = nPairs == 0 ? static_cast<double>(share[t + 1] - share[t])
                               : static_cast<double>(blockPair_[t + 1] - blockPair_[t]) +
                                     kIntakeWeight * static_cast<double>(entryFirst_[t + 1] - entryFirst_[t]);
    // Fresh progress and generations together, so that no earlier step's progress looks current.
    progress_ = std::make_unique<CrossProgress[]>(team);
    lanes_.assign(team, Lane{0, 0, 0, std::vector<std::uint64_t>(team, 0), std::vector<std::uint64_t>(team, 0), {}});
    if (meters_.size() != static_cast<std::size_t>(team)) meters_.assign(team, Meter());
    version_ = pairVersion;
    team_ = team;
}

void ThreadPlan::place(const Scene& s, int t) {
    // t's block in pair order: each cross entry at the next place of its j (so one j's entries
    // come in i order), and each pair's entry or -1.
    const std::vector<Pair>& pairs = s.contacts.pairs;
    const auto beyond = static_cast<std::int32_t>(s.share[t + 1]);
    std::int32_t* next = crossCount_.data() + t * s.particles.size();
    for (std::size_t k = blockPair_[t], end = blockPair_[t + 1]; k < end; ++k) {
        const std::int32_t j = pairs[k].j;
        if (j < beyond) {
            crossSlot_[k] = -1;
            continue;
        }
        const std::int32_t e = next[j]++;
        entryPair_[e] = static_cast<std::int32_t>(k);
        crossSlot_[k] = e;
    }
}

bool ThreadPlan::rebalanceDue(int t) const { return meters_[t].steps == kRebalanceEvery; }

void ThreadPlan::rebalance(Scene& s) {
    // Each thread's speed (its planned work over the time it was busy, waits excluded) and the
    // shares that would make them finish together; moved halfway there, and planned again if the
    // plan's shares of the work are more than 0.5 % from them (the cores need not run at one
    // speed, and the pair lists planned since the last split kept its shares).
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
    double planned = 0, change = 0;
    for (double w : work_) planned += w;
    for (int t = 0; t < team; ++t) {
        fraction_[t] = f[t] / sum;
        change = std::max(change, std::abs(fraction_[t] - work_[t] / std::max(planned, 1e-300)));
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

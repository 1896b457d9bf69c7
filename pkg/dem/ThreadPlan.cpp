#include "ThreadPlan.hpp"

#include <algorithm>
#include <cmath>

#include <omp.h>

#include "../core/Scene.hpp"

namespace healdem {

namespace {
// Tuning (doc/performance.md "Two threads"): the shares are checked against the measured speeds
// every kRebalanceEvery steps; a particle weighs the pairs it is i of plus kMirrorWeight per
// cross entry it is j of (computing it again from the halo).
constexpr std::uint64_t kRebalanceEvery = 256;
constexpr double kMirrorWeight = 1.0;
constexpr std::uint64_t kLastGeneration = (std::uint64_t(1) << 32) - 1;
}  // namespace

bool ThreadPlan::stale(const Scene& s, std::uint64_t pairVersion) const {
    return version_ != pairVersion || !holds(s);
}

void ThreadPlan::split(Scene& s) {
    // Thread t gets the fraction_[t] of the total weight (equal at first, then after the measured
    // speeds); the cross entries that weigh in are those of a first split by pairs alone. The
    // weight of a share is the thread's planned work (the measure of its speed) until the next
    // split: the lists planned in between keep the shares, and the speeds show how far they drift.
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
        if (ownerOf[pr.i] != ownerOf[pr.j]) weight[pr.j] += kMirrorWeight;
    once();
    work_.assign(team, 0);
    for (int t = 0; t < team; ++t)
        for (std::size_t q = share[t]; q < share[t + 1]; ++q) work_[t] += weight[q];
}

void ThreadPlan::make(Scene& s, std::uint64_t pairVersion) {
    const int team = s.team();
    split(s);
    blockPair_.resize(team + 1);
    crossCount_.resize(static_cast<std::size_t>(team) * s.particles.size());
    crossI_.resize(s.particles.size());
    for (int t = 0; t < team; ++t) count(s, t);
    order(s, pairVersion);
    // Fresh progress and generations together, so that no earlier step's progress looks current.
    // (A plan that keeps the shares keeps both: the generations go on rising, and what was
    // published before it carries an older one.)
    progress_ = std::make_unique<HaloProgress[]>(team);
    lanes_.assign(team, Lane{0, 0, 0, std::vector<std::uint64_t>(team, 0), std::vector<CrossHalo>(halo_.size())});
    if (meters_.size() != static_cast<std::size_t>(team)) meters_.assign(team, Meter());
}

bool ThreadPlan::holds(const Scene& s) const {
    return team_ == s.team() && lanes_[s.rank()].generation < kLastGeneration;
}

void ThreadPlan::count(const Scene& s, int t) {
    // The pairs sorted by i are oriented i < j: a pair of t's block is a cross pair when its j
    // lies beyond t's share (a later thread's). Only t writes its share's crossI_ and its row of
    // the counts.
    const std::vector<Pair>& pairs = s.contacts.pairs;
    const std::size_t n = s.particles.size();
    const auto beyond = static_cast<std::int32_t>(s.share[t + 1]);
    const std::size_t k0 = s.contacts.firstPairOf(s.share[t]), k1 = s.contacts.firstPairOf(s.share[t + 1]);
    blockPair_[t] = k0;
    std::int32_t* count = crossCount_.data() + t * n;
    std::fill(count + beyond, count + n, 0);
    std::fill(crossI_.begin() + s.share[t], crossI_.begin() + beyond, 0);
    for (std::size_t k = k0; k < k1; ++k)
        if (pairs[k].j >= beyond) {
            ++count[pairs[k].j];
            crossI_[pairs[k].i] = 1;
        }
}

void ThreadPlan::order(const Scene& s, std::uint64_t pairVersion) {
    // The cross entries in (j, i) order, the order in which j's owner adds their j sides: j by j,
    // and for one j thread by thread (an earlier thread's i are the smaller); the counts turned
    // into places. The halo slots thread by thread in particle order: one per particle that is i
    // or j of a cross pair. Then every block's cross pairs placed, in pair order (so one j's
    // entries come in i order). Linear in the particles and the pairs.
    const int team = s.team();
    const std::vector<Pair>& pairs = s.contacts.pairs;
    const std::size_t n = s.particles.size(), nPairs = pairs.size();
    const std::vector<std::size_t>& share = s.share;
    blockPair_[team] = nPairs;
    entryFirst_.assign(team + 1, 0);
    haloFirst_.assign(team + 1, 0);
    haloParticle_.clear();
    slotOf_.assign(n, -1);
    std::int32_t e = 0;
    for (int u = 0; u < team; ++u) {
        entryFirst_[u] = static_cast<std::size_t>(e);
        haloFirst_[u] = haloParticle_.size();
        for (std::size_t j = share[u]; j < share[u + 1]; ++j) {
            const std::int32_t first = e;
            for (int t = 0; t < u; ++t) {
                std::int32_t& c = crossCount_[t * n + j];
                const std::int32_t k = c;
                c = e;
                e += k;
            }
            if (e > first || crossI_[j]) {
                slotOf_[j] = static_cast<std::int32_t>(haloParticle_.size());
                haloParticle_.push_back(static_cast<std::int32_t>(j));
            }
        }
    }
    entryFirst_[team] = static_cast<std::size_t>(e);
    haloFirst_[team] = haloParticle_.size();
    halo_.resize(haloParticle_.size());
    for (Lane& l : lanes_) l.halo.resize(halo_.size());
    entryPair_.resize(static_cast<std::size_t>(e));
    entryHaloI_.resize(static_cast<std::size_t>(e));
    entryPairs_.resize(static_cast<std::size_t>(e));
    blockCross_.resize(static_cast<std::size_t>(e));
    crossFirst_.assign(team + 1, 0);
    std::size_t b = 0;
    for (int t = 0; t < team; ++t) {
        crossFirst_[t] = b;
        const auto beyond = static_cast<std::int32_t>(share[t + 1]);
        std::int32_t* next = crossCount_.data() + t * n;
        for (std::size_t k = blockPair_[t], end = blockPair_[t + 1]; k < end; ++k) {
            const Pair& pr = pairs[k];
            if (pr.j < beyond) continue;
            const std::int32_t q = next[pr.j]++;
            entryPair_[q] = static_cast<std::int32_t>(k);
            entryPairs_[q] = pr;
            entryHaloI_[q] = slotOf_[pr.i];
            blockCross_[b++] = CrossPair{static_cast<std::int32_t>(k), slotOf_[pr.j]};
        }
    }
    crossFirst_[team] = b;
    version_ = pairVersion;
    team_ = team;
    ++plans_;
}

bool ThreadPlan::rebalanceDue(int t) const { return meters_[t].steps == kRebalanceEvery; }

void ThreadPlan::rebalance(Scene& s) {
    // Each thread's speed (its planned work over the time it was busy, waits excluded) and the
    // shares that would make them finish together; moved halfway there, and planned again if that
    // changes a share by more than 0.5 % (the cores need not run at one speed, and the shares kept
    // across new pair lists since the last split drift with them).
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

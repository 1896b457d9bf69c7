#include "ContactStore.hpp"

#include <algorithm>

namespace healdem {

void ContactStore::prepareMerge(std::size_t n) {
    spareDeltaMax_.resize(n);
    spareXi_.resize(tangential ? n : 0);
}

void ContactStore::mergeRange(const std::vector<Pair>& fresh, std::size_t f0, std::size_t f1, std::int32_t iBegin,
                              std::int32_t iEnd) {
    // Both lists sorted: one pass over the old pairs of the same particles.
    std::size_t o = firstPairOf(iBegin);
    const std::size_t oEnd = firstPairOf(iEnd);
    for (std::size_t n = f0; n < f1; ++n) {
        while (o < oEnd && pairs[o] < fresh[n]) ++o;
        const bool kept = o < oEnd && pairs[o].samePair(fresh[n]);
        spareDeltaMax_[n] = kept ? deltaMax[o] : 0;
        if (tangential) spareXi_[n] = kept ? xi[o] : Vector3r::Zero();
    }
}

void ContactStore::adopt(std::vector<Pair>& fresh, std::vector<ImageShift>& freshShift) {
    pairs.swap(fresh);
    shift.swap(freshShift);
    deltaMax.swap(spareDeltaMax_);
    xi.swap(spareXi_);
    if (!snapshot.empty()) snapshot.assign(pairs.size(), NormalSnapshot{0, 0, 0});  // asked for: keep it sized
    if (logSteps) steps.assign(pairs.size(), ContactStep{});
    ++version;
}

void ContactStore::renumber(const std::vector<std::int32_t>& to) {
    const std::size_t m = pairs.size(), n = to.size();
    // A counting sort by the new i (the new j alongside), then each i's few pairs by j.
    std::vector<Pair>& mapped = sparePairs_;
    mapped.resize(m);
    first_.assign(n + 1, 0);
    for (std::size_t k = 0; k < m; ++k) {
        const std::int32_t a = to[pairs[k].i], b = to[pairs[k].j];
        mapped[k] = {std::min(a, b), std::max(a, b)};
        ++first_[mapped[k].i + 1];
    }
    for (std::size_t i = 0; i < n; ++i) first_[i + 1] += first_[i];
    order_.resize(m);
    for (std::size_t k = 0; k < m; ++k) order_[first_[mapped[k].i]++] = static_cast<std::int32_t>(k);
    for (std::size_t i = 0, k = 0; i < n; k = first_[i++])  // first_[i] is now the end of i's pairs
        std::sort(order_.begin() + k, order_.begin() + first_[i],
                  [&](std::int32_t x, std::int32_t y) { return mapped[x].j < mapped[y].j; });
    spareShift_.resize(m);
    spareDeltaMax_.resize(m);
    spareXi_.resize(tangential ? m : 0);
    for (std::size_t k = 0; k < m; ++k) {
        const std::int32_t o = order_[k];
        const bool turned = to[pairs[o].i] > to[pairs[o].j];
        spareShift_[k] = shift[o];
        if (turned)
            for (std::int32_t& c : spareShift_[k].s) c = -c;
        spareDeltaMax_[k] = deltaMax[o];
        if (tangential) spareXi_[k] = turned ? Vector3r(-xi[o]) : xi[o];
    }
    for (std::size_t k = 0; k < m; ++k) pairs[k] = mapped[order_[k]];
    shift.swap(spareShift_);
    deltaMax.swap(spareDeltaMax_);
    xi.swap(spareXi_);
    ++version;
}

std::size_t ContactStore::touching() const {
    std::size_t n = 0;
    for (Real d : deltaMax) n += d > 0;
    return n;
}

}  // namespace healdem

#include "ContactStore.hpp"

#include <algorithm>

namespace healdem {

void ContactStore::merge(std::vector<Pair>& fresh, std::vector<ImageShift>& freshShift) {
    std::vector<Real>& dm = spareDeltaMax_;
    std::vector<Vector3r>& x = spareXi_;
    dm.assign(fresh.size(), 0);
    x.assign(tangential ? fresh.size() : 0, Vector3r::Zero());
    std::size_t o = 0;
    for (std::size_t n = 0; n < fresh.size() && o < pairs.size(); ++n) {
        while (o < pairs.size() && pairs[o] < fresh[n]) ++o;
        if (o < pairs.size() && pairs[o].samePair(fresh[n])) {
            dm[n] = deltaMax[o];
            if (tangential) x[n] = xi[o];
        }
    }
    pairs.swap(fresh);
    shift.swap(freshShift);
    deltaMax.swap(dm);
    xi.swap(x);
    if (!snapshot.empty()) snapshot.assign(pairs.size(), NormalSnapshot{0, 0, 0});  // asked for: keep it sized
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

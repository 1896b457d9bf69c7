#include "ContactStore.hpp"

#include <algorithm>

namespace healdem {

void ContactStore::merge(std::vector<Pair> fresh, std::vector<ImageShift> freshShift) {
    std::vector<Real> dm(fresh.size(), 0);
    std::vector<Vector3r> x(tangential ? fresh.size() : 0, Vector3r::Zero());
    std::size_t o = 0;
    for (std::size_t n = 0; n < fresh.size() && o < pairs.size(); ++n) {
        while (o < pairs.size() && pairs[o] < fresh[n]) ++o;
        if (o < pairs.size() && pairs[o].samePair(fresh[n])) {
            dm[n] = deltaMax[o];
            if (tangential) x[n] = xi[o];
        }
    }
    pairs = std::move(fresh);
    shift = std::move(freshShift);
    deltaMax = std::move(dm);
    xi = std::move(x);
    ++version;
}

void ContactStore::renumber(const std::vector<std::int32_t>& to) {
    const std::size_t m = pairs.size(), n = to.size();
    std::vector<Pair> mapped(m);
    std::vector<std::int32_t> first(n + 1, 0);
    for (std::size_t k = 0; k < m; ++k) {
        const std::int32_t a = to[pairs[k].i], b = to[pairs[k].j];
        mapped[k] = {std::min(a, b), std::max(a, b)};
        ++first[mapped[k].i + 1];
    }
    // A counting sort by i, then each i's few pairs by j.
    for (std::size_t i = 0; i < n; ++i) first[i + 1] += first[i];
    std::vector<std::int32_t> order(m), fill(first.begin(), first.end() - 1);
    for (std::size_t k = 0; k < m; ++k) order[fill[mapped[k].i]++] = static_cast<std::int32_t>(k);
    for (std::size_t i = 0; i < n; ++i)
        std::sort(order.begin() + first[i], order.begin() + first[i + 1],
                  [&](std::int32_t x, std::int32_t y) { return mapped[x].j < mapped[y].j; });
    std::vector<ImageShift> s(m);
    std::vector<Real> dm(m);
    std::vector<Vector3r> x(tangential ? m : 0);
    for (std::size_t k = 0; k < m; ++k) {
        const std::int32_t o = order[k];
        const bool turned = to[pairs[o].i] > to[pairs[o].j];
        s[k] = shift[o];
        if (turned)
            for (std::int32_t& c : s[k].s) c = -c;
        dm[k] = deltaMax[o];
        if (tangential) x[k] = turned ? Vector3r(-xi[o]) : xi[o];
    }
    std::vector<Pair> sorted(m);
    for (std::size_t k = 0; k < m; ++k) sorted[k] = mapped[order[k]];
    pairs = std::move(sorted);
    shift = std::move(s);
    deltaMax = std::move(dm);
    xi = std::move(x);
    ++version;
}

std::size_t ContactStore::touching() const {
    std::size_t n = 0;
    for (Real d : deltaMax) n += d > 0;
    return n;
}

}  // namespace healdem

#include "SpatialOrder.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "Scene.hpp"

namespace healdem {

namespace {

// Cells of edge about 2 aMax over the periodic cell (positions wrapped into it) or over the
// particles' bounding box, numbered row by row (x fastest): a range of cells is a slab, so the
// threads' shares meet in few pairs, and the pair loop's neighbours lie within two planes of cells.
struct Cells {
    bool periodic;
    Vector3r lo, L;
    Real edge;
    std::uint64_t nc[3];

    Cells(const std::vector<Vector3r>& pos, Real aMax, const PeriodicCell& cell)
        : periodic(cell.enabled), lo(Vector3r::Zero()), L(cell.size), edge(2 * aMax) {
        Vector3r hi = lo;
        if (!periodic && !pos.empty()) {
            lo = hi = pos[0];
            for (const Vector3r& x : pos) {
                lo = lo.cwiseMin(x);
                hi = hi.cwiseMax(x);
            }
        }
        for (int a = 0; a < 3; ++a) {
            const Real n = std::floor((periodic ? L[a] : hi[a] - lo[a]) / edge);
            nc[a] = static_cast<std::uint64_t>(std::min(std::max(n, Real(1)), Real(kMaxCells)));
        }
    }
    std::uint64_t key(const Vector3r& x) const { return (coord(x, 2) * nc[1] + coord(x, 1)) * nc[0] + coord(x, 0); }

private:
    static constexpr int kMaxCells = 1 << 20;
    std::uint64_t coord(const Vector3r& x, int a) const {
        Real u = x[a] - lo[a];
        u = periodic ? (u - L[a] * std::floor(u / L[a])) / L[a] * static_cast<Real>(nc[a]) : u / edge;
        return static_cast<std::uint64_t>(std::min(std::max(u, Real(0)), static_cast<Real>(nc[a] - 1)));
    }
};

bool before(const Vector3r& a, const Vector3r& b) {
    return a[0] < b[0] || (a[0] == b[0] && (a[1] < b[1] || (a[1] == b[1] && a[2] < b[2])));
}

}  // namespace

Reorder inverse(const Reorder& from) {
    Reorder to(from.size());
    for (std::size_t r = 0; r < from.size(); ++r) to[from[r]] = static_cast<std::int32_t>(r);
    return to;
}

Reorder spatialOrder(const std::vector<Vector3r>& pos, Real aMax, const PeriodicCell& cell) {
    const Cells cells(pos, aMax, cell);
    std::vector<std::uint64_t> key(pos.size());
    for (std::size_t i = 0; i < pos.size(); ++i) key[i] = cells.key(pos[i]);
    Reorder from(pos.size());
    std::iota(from.begin(), from.end(), 0);
    // Within a cell by position (two particles at one position are refused by validation; the
    // index only makes the order total).
    std::sort(from.begin(), from.end(), [&](std::int32_t a, std::int32_t b) {
        if (key[a] != key[b]) return key[a] < key[b];
        if (before(pos[a], pos[b])) return true;
        if (before(pos[b], pos[a])) return false;
        return a < b;
    });
    return from;
}

double disorder(const std::vector<Vector3r>& pos, Real aMax, const PeriodicCell& cell) {
    if (pos.size() < 2) return 0;
    const Cells cells(pos, aMax, cell);
    std::size_t out = 0;
    std::uint64_t last = cells.key(pos[0]);
    for (std::size_t i = 1; i < pos.size(); ++i) {
        const std::uint64_t k = cells.key(pos[i]);
        out += k < last;
        last = k;
    }
    return static_cast<double>(out) / static_cast<double>(pos.size() - 1);
}

Real orderFreeSum(std::vector<Real> values) {
    std::sort(values.begin(), values.end());
    return std::accumulate(values.begin(), values.end(), Real(0));
}

}  // namespace healdem

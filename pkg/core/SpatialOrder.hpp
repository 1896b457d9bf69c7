// The order a run keeps its particles in (doc/threads.md "Spatial order"): cells of about a
// particle diameter, numbered row by row, so that particles near in space are near in memory (the
// pair loop and the neighbour search stream instead of jumping about) and a contiguous range of
// particles is a slab of space (a thread's share meets another's in few pairs). Ties within a cell
// go by position, never by the user's index: a shuffled input gets the same order, hence the same
// pair order and the same sums, bit for bit.
#pragma once
#include <cstdint>
#include <vector>

#include "Math.hpp"

namespace healdem {

struct PeriodicCell;

// A particle order: from[r] is the index, in the current storage, of the particle to be put at r.
using Reorder = std::vector<std::int32_t>;

// v[r] = old v[from[r]], in place (the same buffer: numpy views stay live). The copy of the old
// values lives on between calls: a run reorders at its start and end and around each callback,
// and fresh memory of that size costs page faults every time.
template <class T>
void permute(std::vector<T>& v, const Reorder& from) {
    if (v.size() != from.size()) return;  // not per particle (e.g. tangential history off)
    static thread_local std::vector<T> old;
    old.assign(v.begin(), v.end());
    for (std::size_t r = 0; r < from.size(); ++r) v[r] = old[from[r]];
}

// The inverse of an order: to[from[r]] = r.
Reorder inverse(const Reorder& from);

// The spatial order of particles at `pos` with largest radius aMax (cells of edge 2 aMax).
Reorder spatialOrder(const std::vector<Vector3r>& pos, Real aMax, const PeriodicCell& cell);

// The share of neighbours in storage that are out of spatial order (0 right after spatialOrder).
double disorder(const std::vector<Vector3r>& pos, Real aMax, const PeriodicCell& cell);

// A sum that does not depend on the order of the values (of the sorted values), for the few
// scene-wide sums a run makes at its start (total mass, mean radius).
Real orderFreeSum(std::vector<Real> values);

}  // namespace healdem

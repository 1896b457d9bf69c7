// The candidate pairs of the neighbour list and the history of each (δmax, and ξ only when the
// scene has friction), as arrays indexed by pair. Pairs are kept sorted by (i, j) with i < j:
// a rebuild merges the old and new sorted lists so that history carries over, and the fixed
// order makes every per-particle sum independent of how often the list is rebuilt.
#pragma once
#include <algorithm>
#include <cstdint>
#include <vector>

#include "Math.hpp"

namespace healdem {

// 8 bytes: the pair loop streams them every step.
struct Pair {
    std::int32_t i, j;       // i < j
    bool operator<(const Pair& o) const { return i < o.i || (i == o.i && j < o.j); }
    bool samePair(const Pair& o) const { return i == o.i && j == o.j; }
};

// Periodic image of j: r_ij = r_i - r_j + shift ⊙ L. Positions are never wrapped, so the shift
// grows with the cells a particle has crossed: 32 bits never overflow.
struct ImageShift {
    std::int32_t s[3];
};

// What the law computed for a pair in one step, for an engine that asked for it (healing
// detection): the total normal force f_n (dashpot included), δ and δ̇; all 0 if not touching.
struct NormalSnapshot {
    Real fn, delta, deltaDot;  // [1e3 N], [mm], [mm/µs] (δ̇ > 0 approaching)
};

// What the law did to one contact in one step, for the energy balance (an EnergyTracker asked for
// it; pkg/dem/EnergyTracker.hpp): its geometry and forces at the step's force evaluation, and what
// that evaluation dissipated. `touching` false: no contact this step (the rest is stale).
struct ContactStep {
    bool touching = false;
    std::int32_t i = 0, j = 0;       // the particles (storage order), j = -1 for a wall
    Vector3r normal, vt, xi;         // n (j to i), v_t with the step's half-step velocities, ξ after
    Real armI, armJ, deltaDot;       // a'_i, a'_j, δ̇ (v⁻) [mm], [mm/µs]
    Real delta, deltaMax, kc;        // δ, δmax after, the k'c used
    Real k1, slope, kt;              // k1, (k2-k1)/δ*, kt (0 without ξ)
    Real fHys, fDashpot, gammaT;     // f_hys, γn δ̇ (0 without normal viscosity), γt (0 without)
    Real stored;                     // the normal spring's stored energy at (δ, δmax, k'c)
    Real plastic, slip;              // dissipated by δmax growth and by sliding in this evaluation
    // At the step a contact opens (touching false): the energy of the tangential spring the law
    // drops with its history, kt |ξ|²/2 + kt ξ·v_t Δt/2 at the half step; 0 once the tracker took it.
    Real released = 0;
};

struct ContactStore {
    std::vector<Pair> pairs;
    std::vector<ImageShift> shift;   // per pair (read when the list changes, not every step)
    std::vector<Real> deltaMax;      // 0 for a pair not touching
    std::vector<Vector3r> xi;        // empty unless tangential history is kept
    bool tangential = false;         // keep ξ (the scene has friction)
    // Per pair, when not empty: the law's values of the step (the InteractionLoop fills it while
    // it is not empty; an engine that needs them sizes it before that step and clears it after).
    std::vector<NormalSnapshot> snapshot;
    // Per pair while `logSteps` (an EnergyTracker asked; kept sized by adopt), the law's records of
    // the step for the energy balance, the walls' in WallContacts::steps.
    bool logSteps = false;
    std::vector<ContactStep> steps;
    std::uint64_t version = 0;       // changes whenever the pair list does (caches key on it)

    std::size_t size() const { return pairs.size(); }
    // The first pair whose i is at least `i` (the list is sorted by i): the pairs of particles
    // [a, b) are [firstPairOf(a), firstPairOf(b)).
    std::size_t firstPairOf(std::size_t i) const {
        return std::lower_bound(pairs.begin(), pairs.end(), Pair{static_cast<std::int32_t>(i), -1}) - pairs.begin();
    }
    void setTangential(bool on) {
        tangential = on;
        xi.assign(on ? pairs.size() : 0, Vector3r::Zero());
    }
    // Replace the pair list by `fresh` (sorted), carrying the history of pairs present in both,
    // in three parts so that threads can share the middle one: size the history for n pairs;
    // take it over for fresh[f0, f1), the pairs of the particles i in [iBegin, iEnd) (any split
    // of the particles, on any thread); then swap the fresh list and its shifts in. The old list
    // is swapped into the arguments: a caller that keeps them reuses their memory.
    void prepareMerge(std::size_t n);
    void mergeRange(const std::vector<Pair>& fresh, std::size_t f0, std::size_t f1, std::int32_t iBegin,
                    std::int32_t iEnd);
    void adopt(std::vector<Pair>& fresh, std::vector<ImageShift>& freshShift);
    // The particles were renumbered (particle i is now to[i], Scene::reorder): each pair mapped,
    // turned where needed so that i < j (a turned pair's shift and ξ change sign, exactly, as
    // r_ji = -r_ij), and the list sorted again.
    void renumber(const std::vector<std::int32_t>& to);
    std::size_t touching() const;  // pairs with history, i.e. in contact after the last step

private:
    // The arrays a merge or renumber fills, swapped in: their memory is reused, not allocated
    // (and page-faulted) anew at every rebuild and run.
    std::vector<Pair> sparePairs_;
    std::vector<ImageShift> spareShift_;
    std::vector<Real> spareDeltaMax_;
    std::vector<Vector3r> spareXi_;
    std::vector<std::int32_t> order_, first_;
};

}  // namespace healdem

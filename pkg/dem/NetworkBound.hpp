// The stability bound of a contact network (doc/stability.md "What the bound is not"): dt_stable
// is the bound of one contact on the lightest pair, but a particle with several contacts has
// faster modes (a chain of 8 is unstable above 0.72 dt_stable). Leapfrog on the undamped network
// of translational springs is stable below 2/ω_max, ω_max² the largest eigenvalue of M⁻¹K, with
// every touching contact at its stiffest normal branch k2 along n and kt across it where it has
// friction, walls fixed. Spins, dashpots and massive walls are left out, so the bound is an
// optimistic one: a Δt above it is unstable for sure.
#pragma once
#include <cstdint>
#include <vector>

#include "../core/Math.hpp"

namespace healdem {

class Scene;

struct Spring {
    std::int32_t i, j;  // the particles (storage order); j < 0: a wall, which does not move
    Vector3r n;         // unit normal
    Real kn, ks;        // along n and across it [mg/µs²]
};

// Every contact touching now (overlap from the positions): pairs of the contact list and
// particles on a wall, with the InteractionLoop's mixing (Ip2).
std::vector<Spring> networkSprings(const Scene& scene);

// Gershgorin's bound for the blocks of M^-1/2 K M^-1/2, λ_max <= max_i Σ_c max(kn, ks)
// (1/m_i + 1/sqrt(m_i m_j)), O(springs): 2/sqrt of it is a Δt that is surely stable (exact for a
// pair; the chain's limit for long chains; about dt_stable/sqrt(z) in a packing of coordination z).
Real gershgorinTimeStep(const std::vector<Spring>& springs, const std::vector<Real>& mass);
// 2/ω_max by power iteration (`iterations` sweeps from a fixed start; the Rayleigh quotient
// approaches ω_max² from below, so the Δt it gives from above). Infinite without springs.
Real networkTimeStep(const std::vector<Spring>& springs, const std::vector<Real>& mass, int iterations = 300);

}  // namespace healdem

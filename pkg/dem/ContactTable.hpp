// The contacts' forces and stored energies as the law gives them for a scene's current state
// (positions, half-step velocities, history), for Python: force chains, VTK, energies. One row per
// touching particle pair and per touching particle-wall contact, evaluated with the InteractionLoop's
// constants and order of operations (one contact at a time, the general law); the history is
// read, never written.
#pragma once
#include <cstdint>
#include <vector>

#include "../core/Math.hpp"
#include "HealPhys.hpp"

namespace healdem {

class Scene;

struct ContactRow {
    std::int32_t i, j;         // particles i < j, or j = -1 - w for wall w
    Vector3r normal;           // n, from j to i
    Real delta, deltaDot;      // overlap [mm] and its rate [mm/µs]
    Real deltaMax;             // δmax after this evaluation [mm]
    Real kc;                   // the contact's k'c [mg/µs²]
    Real fHys, fn;             // elasto-plastic-adhesive force and the total normal force on i along n
    Vector3r ft;               // tangential force on i
    int branch;                // Law2's Branch: 1 loading, 2 un/reloading, 3 limit (δmax = δ*), 4 adhesive
    bool slip;                 // at the Coulomb limit
    Real eNormal, eTangential;  // stored energies [mg mm²/µs²] (storedNormalEnergy, kt |ξ|²/2)
};

std::vector<ContactRow> contactTable(const Scene& scene);

// The energy stored in a contact's normal spring at overlap δ with history δmax (δ <= δmax, or
// δmax = δ*): the work the law returns when the contact opens quasi-statically, along its
// un/reloading line k*(δ - δ0) and, below the crossing δc = k* δ0/(k* + k'c), the adhesive branch
// -k'c δ (which lowers δmax but is the same line for every δmax). Negative on an adhesive contact:
// opening it takes work. Luding 2008 eqs. 4-6 integrated.
Real storedNormalEnergy(Real delta, Real deltaMax, const HealPhys& p, Real kc);

}  // namespace healdem

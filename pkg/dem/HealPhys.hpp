// HealPhys: the constants of one contact, computed once by an Ip2 functor when the contact is
// created; HealHistory: the state the contact carries from step to step (MercuryDPM separates
// species and interaction the same way). The adhesion k'c is deliberately absent from HealPhys:
// it is read live from the particles' current kc every step (healing changes it).
#pragma once
#include "../core/Math.hpp"

namespace healdem {

struct HealPhys {
    Real k1, k2;          // loading and maximal stiffness [mg/µs²]
    Real kt;              // tangential stiffness [mg/µs²]
    Real gamma_n;         // normal viscosity γn [mg/µs]
    Real gamma_t;         // tangential viscosity γt [mg/µs]
    Real mu;              // Coulomb coefficient [-]
    Real deltaF;          // δf = φf a12 [mm]
    Real deltaStar;       // δ* = k2 δf / (k2 - k1): overlap where k* reaches k2 [mm]
    Real plasticSlope;    // (k2 - k1) / δ*, so that k* = k1 + plasticSlope δmax [mg/µs²/mm]
};

struct HealHistory {
    Real deltaMax = 0;                   // largest overlap reached, lowered on the adhesive branch [mm]
    Vector3r xi = Vector3r::Zero();      // tangential spring ξ [mm]
};

}  // namespace healdem

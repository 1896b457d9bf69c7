// HealMat: the material (MercuryDPM would say "species") of Luding's elasto-plastic, adhesive,
// viscous, frictional contact law, with the defaults of Herbst & Luding 2008, Table 1.
// Units: mm, mg, µs (force 1e3 N, stiffness 1e6 N/m, stress 1e9 Pa).
#pragma once
#include "../core/Math.hpp"

namespace healdem {

struct HealMat {
    Real density = 2;      // ρ [mg/mm³]
    Real k1 = 2.5;         // initial (virgin) loading stiffness [mg/µs²]
    Real k2 = 5;           // maximal un/re-loading stiffness [mg/µs²]
    Real kc = 1;           // adhesion stiffness, initial per-particle value [mg/µs²]
    Real kt = 1;           // tangential spring stiffness [mg/µs²]
    Real mu = 1;           // Coulomb friction coefficient [-]
    Real gamma_n = 5e-5;   // normal viscosity [mg/µs]
    Real gamma_t = 1e-5;   // tangential viscosity [mg/µs]
    Real phi_f = 0.05;     // dimensionless plastic ("fluid") overlap φf [-]

    // Throws std::invalid_argument naming the first invalid parameter (MODEL.md "Valid ranges").
    void validate() const;
};

}  // namespace healdem

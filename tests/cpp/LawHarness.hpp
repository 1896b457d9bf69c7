// A contact of the paper's material driven directly through Law2 (the production kernel):
// overlap, rates and normal are set by hand, the history persists between calls.
#pragma once
#include "dem/HealMat.hpp"
#include "dem/Ip2_HealMat_HealMat_HealPhys.hpp"
#include "dem/Law2_ScGeom_HealPhys_Luding.hpp"

#include <vector>

namespace healdem::test {

// n + 1 evenly spaced values from `from` to `to`.
inline std::vector<Real> ramp(Real from, Real to, int n) {
    std::vector<Real> v(n + 1);
    for (int k = 0; k <= n; ++k) v[k] = from + (to - from) * k / n;
    return v;
}

struct LawHarness {
    HealMat mat;
    Real radius = 0.005;
    Real kc = 1;
    Real dt = 5e-6;
    HealPhys phys;
    HealHistory hist;
    ScGeom geom{};
    Real a12;

    explicit LawHarness(HealMat m = HealMat(), Real a12_ = 0.005) : mat(m), kc(m.kc), a12(a12_) {
        phys = Ip2_HealMat_HealMat_HealPhys::go(mat, mat, a12);
        geom.normal = Vector3r(0, 0, 1);
        geom.vt = Vector3r::Zero();
        geom.deltaDot = 0;
    }
    // Independent values from the paper's definitions (not from HealPhys).
    Real deltaF() const { return mat.phi_f * a12; }
    Real deltaStar() const { return mat.k2 / (mat.k2 - mat.k1) * deltaF(); }

    LudingForce at(Real delta, Real deltaDot = 0, Vector3r vt = Vector3r::Zero()) {
        geom.delta = delta;
        geom.deltaDot = deltaDot;
        geom.vt = vt;
        LudingForce f;
        Law2_ScGeom_HealPhys_Luding::go(geom, phys, kc, dt, hist, f);
        return f;
    }
};

}  // namespace healdem::test

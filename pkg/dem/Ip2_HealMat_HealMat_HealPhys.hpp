// Ip2 functors: the constants of a new contact from the two materials (MODEL.md "Per-particle
// adhesion and its mixing"): every stiffness and viscosity (and φf) by the harmonic mean, μ by
// the minimum; for a wall, everything from the particle but μ, which is the wall's.
#pragma once
#include <algorithm>

#include "../core/Wall.hpp"
#include "HealMat.hpp"
#include "HealPhys.hpp"

namespace healdem {

// Harmonic mean 2ab/(a+b), 0 when either is 0 (so one non-adhesive partner switches adhesion off),
// and exactly a when a == b (2a²/2a can round off a's last bit).
HEALDEM_INLINE Real harmonicMean(Real a, Real b) {
    if (a == b) return a;
    return (a > 0 && b > 0) ? 2 * a * b / (a + b) : 0;
}

// a12 = 2 a_i a_j / (a_i + a_j) of two spheres; a wall is a sphere of infinite radius: 2 a_i.
HEALDEM_INLINE Real contactSize(Real ai, Real aj) { return 2 * ai * aj / (ai + aj); }
HEALDEM_INLINE Real wallContactSize(Real ai) { return 2 * ai; }

// The contact's effective adhesion k'c from the particles' current kc (read every step).
HEALDEM_INLINE Real contactKc(Real kcI, Real kcJ) { return harmonicMean(kcI, kcJ); }

namespace detail {
inline HealPhys makePhys(Real k1, Real k2, Real kt, Real gn, Real gt, Real mu, Real phiF, Real a12) {
    HealPhys p;
    p.k1 = k1;
    p.k2 = k2;
    p.kt = kt;
    p.gamma_n = gn;
    p.gamma_t = gt;
    p.mu = mu;
    p.deltaF = phiF * a12;
    p.deltaStar = k2 / (k2 - k1) * p.deltaF;  // the paper's δ_material
    p.plasticSlope = (k2 - k1) / p.deltaStar;
    return p;
}
}  // namespace detail

struct Ip2_HealMat_HealMat_HealPhys {
    static HealPhys go(const HealMat& mi, const HealMat& mj, Real a12) {
        return detail::makePhys(harmonicMean(mi.k1, mj.k1), harmonicMean(mi.k2, mj.k2),
                                harmonicMean(mi.kt, mj.kt), harmonicMean(mi.gamma_n, mj.gamma_n),
                                harmonicMean(mi.gamma_t, mj.gamma_t), std::min(mi.mu, mj.mu),
                                harmonicMean(mi.phi_f, mj.phi_f), a12);
    }
};

// The constants depend on the contact size a12 only through δf = φf a12 and δ* ∝ a12, so the
// interaction loop mixes each material pair once (Ip2 with a12 = 1) and rescales per contact.
HEALDEM_INLINE HealPhys scaleToContact(const HealPhys& unit, Real a12) {
    HealPhys p = unit;
    p.deltaF = unit.deltaF * a12;
    p.deltaStar = unit.deltaStar * a12;
    p.plasticSlope = unit.plasticSlope / a12;
    return p;
}

struct Ip2_HealMat_Wall_HealPhys {
    static HealPhys go(const HealMat& m, const Wall& w, Real a12) {
        return detail::makePhys(m.k1, m.k2, m.kt, m.gamma_n, m.gamma_t, w.mu, m.phi_f, a12);
    }
};

}  // namespace healdem

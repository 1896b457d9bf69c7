// Law2_ScGeom_HealPhys_Luding: Luding's elasto-plastic, adhesive, viscous, frictional contact
// law (Luding 2008, Granular Matter 10:235; Herbst & Luding 2008 Sect. 2), exactly as fixed by
// doc/design/MODEL.md. Stateless apart from the contact's own HealHistory, and shared by
// every caller (the interaction loop and the LawTester), so that what is tested is what runs.
//
// The effect set Fx is a compile-time list of the physics a scene has, so that a scene without
// (say) friction runs a kernel without the tangential code; AllEffects is the general kernel.
#pragma once
#include <algorithm>
#include <cmath>

#include "EffectSet.hpp"
#include "HealPhys.hpp"
#include "ScGeom.hpp"

namespace healdem {

using AllEffects = EffectSet<true, true, true, true>;  // the general kernel

// Which piece of the normal force law produced f_hys this step (MODEL.md "Normal force").
enum class Branch : int {
    None = 0,       // not touching (δ <= 0): no force, history dropped
    Loading = 1,    // virgin loading, f = k1 δ (δ reached a new maximum)
    Unloading = 2,  // un/reloading line f = k*(δ - δ0) below δmax
    Limit = 3,      // δmax capped at δ*: reversible f = k2 (δ - δf)
    Adhesive = 4,   // clamped to the adhesive branch f = -k'c δ, δmax lowered
};

struct LudingForce {
    Real fHys = 0;                   // elasto-plastic-adhesive part f_hys [mg mm/µs²]
    Real fn = 0;                     // total normal force f_hys + γn δ̇ on i along n
    Vector3r ft = Vector3r::Zero();  // tangential force on i
    Vector3r xiTrial;                // ξ before the Coulomb limit (rotated, plus v_t Δt): the slip's start
    Branch branch = Branch::None;
    bool slip = false;               // Coulomb limit reached this step
};

struct Law2_ScGeom_HealPhys_Luding {
    // Normal force, MODEL.md steps 1-5, for a touching pair (g.delta > 0).
    template <class Fx>
    static void normal(const ScGeom& g, const HealPhys& p, Real kc, HealHistory& h, LudingForce& f) {
        const Real d = g.delta;
        const bool virgin = d >= h.deltaMax;
        h.deltaMax = std::min(std::max(h.deltaMax, d), p.deltaStar);
        // k*(δ - δ0) with k* = k1 + s δmax (s = (k2-k1)/δ*) and k* δ0 = (k* - k1) δmax: the same
        // line written without the division by k*; exactly k1 δ on virgin loading (δmax = δ).
        f.fHys = p.k1 * d + p.plasticSlope * h.deltaMax * (d - h.deltaMax);
        const Real kcEff = Fx::adhesion ? kc : Real(0);
        if (f.fHys < -kcEff * d) {
            // Adhesive branch: stay on -k'c δ and lower δmax so that the un/reloading line
            // k*(δmax)(δ - δ0(δmax)) passes through (δ, -k'c δ): the positive root of
            // (k2-k1)/δ* δmax² - (k2-k1)/δ* δ δmax - (k1 + k'c) δ = 0.
            f.fHys = -kcEff * d;
            h.deltaMax = Real(0.5) * (d + std::sqrt(d * d + 4 * (p.k1 + kcEff) * d / p.plasticSlope));
            f.branch = Branch::Adhesive;
        } else if (h.deltaMax >= p.deltaStar) {
            f.branch = Branch::Limit;
        } else {
            f.branch = virgin ? Branch::Loading : Branch::Unloading;
        }
        // The dashpot acts on every branch, after the clamp (MODEL.md step 5).
        f.fn = Fx::normalViscosity ? f.fHys + p.gamma_n * g.deltaDot : f.fHys;
    }

    // Tangential force, MODEL.md "Tangential force" 1-3; needs f.fn of this step.
    template <class Fx>
    static void tangential(const ScGeom& g, const HealPhys& p, Real kc, Real dt, HealHistory& h,
                           LudingForce& f) {
        Vector3r& xi = h.xi;
        // 1. Rotate ξ into the current tangent plane, keeping its length: remove the normal part
        //    c = n·ξ and rescale by sqrt(|ξ|²/(|ξ|² - c²)) = 1/sqrt(1 - ε), ε = c²/|ξ|². The plane
        //    turns by a small angle per step, ε ≲ (ω Δt)², where the series 1 + ε/2 + 3ε²/8 is
        //    exact to rounding (the next term, 5ε³/16, is below 1e-18 for ε < 1e-6) and spares a
        //    square root on the per-contact critical path. Below ε = 1e-16 the factor rounds to
        //    exactly 1 (ε/2 < 2^-53), so the division for ε is skipped there (slow contacts).
        const Real len2 = xi.squaredNorm();
        const Real c = g.normal.dot(xi);
        xi -= c * g.normal;
        if (c * c >= Real(1e-16) * len2 && len2 > 0) {
            const Real eps = c * c / len2;
            xi *= eps < Real(1e-6) ? 1 + eps * (Real(0.5) + Real(0.375) * eps)
                  : eps < 1        ? 1 / std::sqrt(1 - eps)
                                   : Real(0);  // ξ along n: no tangential direction is left
        }
        // 2. Elastic trial force.
        xi += g.vt * dt;
        f.xiTrial = xi;
        f.ft = -p.kt * xi;
        if (Fx::tangentialViscosity) f.ft -= p.gamma_t * g.vt;
        // 3. Coulomb limit, shifted by the adhesion (Luding 2008): zero on the adhesive branch.
        const Real kcEff = Fx::adhesion ? kc : Real(0);
        const Real ftMax = p.mu * std::max(Real(0), f.fn + kcEff * g.delta);
        const Real ft2 = f.ft.squaredNorm();
        f.slip = ft2 > ftMax * ftMax;
        if (f.slip) {
            f.ft *= ftMax / std::sqrt(ft2);
            // Spring consistent with the sliding force: -kt ξ - γt v_t = f_t.
            if (p.kt > 0) {
                xi = f.ft;
                if (Fx::tangentialViscosity) xi += p.gamma_t * g.vt;
                xi /= -p.kt;
            } else {
                xi.setZero();
            }
        }
    }

    // The whole law for one contact. Returns false when the pair no longer touches (δ <= 0):
    // then the force is zero and the history is reset (no recovery of opened contacts).
    template <class Fx = AllEffects>
    static bool go(const ScGeom& g, const HealPhys& p, Real kc, Real dt, HealHistory& h,
                   LudingForce& f) {
        if (!(g.delta > 0)) {
            h = HealHistory();
            f = LudingForce();
            return false;
        }
        normal<Fx>(g, p, kc, h, f);
        if (Fx::friction) tangential<Fx>(g, p, kc, dt, h, f);
        return true;
    }
};

}  // namespace healdem

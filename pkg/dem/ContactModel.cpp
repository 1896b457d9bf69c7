#include "ContactModel.hpp"

#include <algorithm>
#include <cmath>

#include "../core/Scene.hpp"
#include "../core/SpatialOrder.hpp"
#include "HealMat.hpp"

namespace healdem {

namespace {
// Which materials the particles use (material indices are validated when a run starts).
std::vector<bool> usedMaterials(const Scene& scene) {
    std::vector<bool> used(scene.materials.size(), false);
    for (std::int32_t m : scene.particles.material)
        if (m >= 0 && static_cast<std::size_t>(m) < used.size()) used[m] = true;
    return used;
}
}  // namespace

void declareContactEffects(const Scene& scene, Effects& fx) {
    const Particles& p = scene.particles;
    for (std::size_t i = 0; i < p.size(); ++i)
        if (p.kc[i] > 0) fx.adhesion = fx.pairAdhesion = true;
    const std::vector<bool> used = usedMaterials(scene);
    bool anyKt = false, anyMu = false, anyGammaT = false;
    for (std::size_t m = 0; m < used.size(); ++m) {
        if (!used[m]) continue;
        const HealMat& mat = healMat(scene, m);
        fx.normalViscosity = fx.normalViscosity || mat.gamma_n > 0;
        anyKt = anyKt || mat.kt > 0;
        anyGammaT = anyGammaT || mat.gamma_t > 0;
        anyMu = anyMu || mat.mu > 0;
    }
    for (const Wall& w : scene.walls) {
        fx.adhesion = fx.adhesion || w.kc > 0;
        anyMu = anyMu || w.mu > 0;
    }
    // Friction needs a Coulomb limit and something to resist sliding (MODEL.md "Tangential force").
    fx.friction = fx.friction || (anyMu && (anyKt || anyGammaT));
    fx.tangentialViscosity = fx.tangentialViscosity || (fx.friction && anyGammaT);
    fx.rotation = fx.rotation || fx.friction;
}

void contactOscillators(const Scene& scene, std::vector<Oscillator>& b) {
    using Kind = Oscillator::Kind;
    const Particles& p = scene.particles;
    // The two lightest particles form the lightest pair; a wall contact has m12 = m (a fixed or
    // driven wall) or m m_w/(m + m_w) (a pressure-controlled wall of mass m_w).
    Real m1 = TimeStepInfo::kInf, m2 = m1, kcMax = scene.effects.kcReachable, totalMass = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        if (p.mass[i] < m1) {
            m2 = m1;
            m1 = p.mass[i];
        } else if (p.mass[i] < m2) {
            m2 = p.mass[i];
        }
        kcMax = std::max(kcMax, p.kc[i]);
    }
    totalMass = orderFreeSum(p.mass);  // the same numbers for any particle order
    if (p.size() == 1) m2 = m1;
    const Real m12 = m1 * m2 / (m1 + m2);
    // The constants of the materials the particles use (a material's kc is each particle's
    // starting kc, already in p.kc).
    const std::vector<bool> used = usedMaterials(scene);
    Real k2 = 0, kt = 0, gn = 0, gt = 0;
    for (std::size_t m = 0; m < used.size(); ++m) {
        if (!used[m]) continue;
        const HealMat& mat = healMat(scene, m);
        k2 = std::max(k2, mat.k2);
        kt = std::max(kt, mat.kt);
        gn = std::max(gn, mat.gamma_n);
        gt = std::max(gt, mat.gamma_t);
    }
    b.push_back({"k2, lightest sphere pair", Kind::Normal, k2, m12, gn});
    b.push_back({"kc (adhesive branch), lightest sphere pair", Kind::Adhesive, kcMax, m12, 0});
    // Tangential spring with rolling: effective mass m12 / (1 + m a²/I) = 2/7 m12 for spheres.
    if (scene.effects.friction) b.push_back({"kt with rotation, lightest sphere pair", Kind::Tangential, kt, m12 * 2 / 7, gt});
    for (const Wall& w : scene.walls) {
        Real mw = TimeStepInfo::kInf;
        if (w.mode == WallMode::Pressure) mw = w.mass > 0 ? w.mass : defaultWallMass(totalMass, p.size());
        const Real m = std::isinf(mw) ? m1 : m1 * mw / (m1 + mw);
        b.push_back({"k2, lightest sphere on wall " + w.name(), Kind::Normal, k2, m, gn});
        b.push_back({"kc_wall (adhesive branch) of wall " + w.name(), Kind::Adhesive, w.kc, m1, 0});
    }
}

}  // namespace healdem

#include "Effects.hpp"

#include <algorithm>
#include <vector>

#include "../core/Scene.hpp"

namespace healdem {

std::string Effects::describe() const {
    std::string s;
    auto add = [&](bool on, const char* name) {
        if (on) s += (s.empty() ? "" : " ") + std::string(name);
    };
    add(adhesion, "adhesion");
    add(friction, "friction");
    add(normalViscosity, "normal-viscosity");
    add(tangentialViscosity, "tangential-viscosity");
    add(backgroundDamping, "background-damping");
    add(rotation, "rotation");
    return s.empty() ? "none" : s;
}

bool Effects::covers(const Effects& o) const {
    return (adhesion || !o.adhesion) && (friction || !o.friction) && (normalViscosity || !o.normalViscosity) &&
           (tangentialViscosity || !o.tangentialViscosity) && (backgroundDamping || !o.backgroundDamping) &&
           (rotation || !o.rotation) && kcReachable >= o.kcReachable;
}

Effects Effects::united(const Effects& o) const {
    Effects u;
    u.adhesion = adhesion || o.adhesion;
    u.friction = friction || o.friction;
    u.normalViscosity = normalViscosity || o.normalViscosity;
    u.tangentialViscosity = tangentialViscosity || o.tangentialViscosity;
    u.backgroundDamping = backgroundDamping || o.backgroundDamping;
    u.rotation = rotation || o.rotation;
    u.kcReachable = std::max(kcReachable, o.kcReachable);
    return u;
}

Effects deriveEffects(const Scene& scene) {
    Effects fx;
    const Particles& p = scene.particles;
    std::vector<bool> used(scene.materials.size(), false);
    for (std::size_t i = 0; i < p.size(); ++i) {
        const std::int32_t m = p.material[i];
        if (m >= 0 && static_cast<std::size_t>(m) < used.size()) used[m] = true;  // validated when a run starts
        if (p.kc[i] > 0) fx.adhesion = true;
    }
    bool anyKt = false, anyMu = false, anyGammaT = false;
    for (std::size_t m = 0; m < used.size(); ++m) {
        if (!used[m]) continue;
        const HealMat& mat = scene.materials[m];
        fx.normalViscosity = fx.normalViscosity || mat.gamma_n > 0;
        anyKt = anyKt || mat.kt > 0;
        anyGammaT = anyGammaT || mat.gamma_t > 0;
        anyMu = anyMu || mat.mu > 0;
    }
    for (const Wall& w : scene.walls) {
        fx.adhesion = fx.adhesion || w.kc > 0;
        anyMu = anyMu || w.mu > 0;
    }
    for (const auto& e : scene.engines) e->declare(fx);
    fx.adhesion = fx.adhesion || fx.kcReachable > 0;
    // Friction needs a Coulomb limit and something to resist sliding (MODEL.md "Tangential force").
    fx.friction = anyMu && (anyKt || anyGammaT);
    fx.tangentialViscosity = fx.friction && anyGammaT;
    fx.rotation = fx.friction;
    return fx;
}

}  // namespace healdem

#include "Effects.hpp"

#include <algorithm>

#include "Scene.hpp"

namespace healdem {

std::string Effects::describe() const {
    std::string s;
    auto add = [&](bool on, const char* name) {
        if (on) s += (s.empty() ? "" : " ") + std::string(name);
    };
    add(pairAdhesion, "adhesion");
    add(adhesion && !pairAdhesion, "wall-adhesion");
    add(friction, "friction");
    add(normalViscosity, "normal-viscosity");
    add(tangentialViscosity, "tangential-viscosity");
    add(backgroundDamping, "background-damping");
    add(rotation, "rotation");
    return s.empty() ? "none" : s;
}

bool Effects::covers(const Effects& o) const {
    return (adhesion || !o.adhesion) && (pairAdhesion || !o.pairAdhesion) && (friction || !o.friction) &&
           (normalViscosity || !o.normalViscosity) && (tangentialViscosity || !o.tangentialViscosity) &&
           (backgroundDamping || !o.backgroundDamping) && (rotation || !o.rotation) && kcReachable >= o.kcReachable;
}

Effects Effects::united(const Effects& o) const {
    Effects u;
    u.adhesion = adhesion || o.adhesion;
    u.pairAdhesion = pairAdhesion || o.pairAdhesion;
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
    for (const auto& e : scene.engines) e->declare(scene, fx);
    fx.pairAdhesion = fx.pairAdhesion || fx.kcReachable > 0;
    fx.adhesion = fx.adhesion || fx.pairAdhesion;
    return fx;
}

}  // namespace healdem

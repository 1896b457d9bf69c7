// BackgroundDamping: viscous drag on every particle against the background (Herbst & Luding
// 2008 Sect. 2.4): f_i -= γb v_i, q_i -= γbr a_i² ω_i (the torque only when rotation is active).
#pragma once
#include "../core/Engine.hpp"
#include "../core/Scene.hpp"
#include "../core/Validate.hpp"

namespace healdem {

class BackgroundDamping : public Engine {
public:
    Real gammaB = 2e-4;   // translational background viscosity γb [mg/µs]
    Real gammaBr = 5e-5;  // rotational background viscosity γbr [mg/µs]

    std::string name() const override { return "BackgroundDamping"; }
    void validate() const {
        requireNonNegative("BackgroundDamping.gamma_b", gammaB, "mg/µs");
        requireNonNegative("BackgroundDamping.gamma_br", gammaBr, "mg/µs");
    }
    void declare(Effects& fx) const override { fx.backgroundDamping = gammaB > 0 || gammaBr > 0; }
    void start(Scene&) override { validate(); }
    bool shared() const override { return true; }
    void action(Scene& scene) override {
        Particles& p = scene.particles;
        const bool rotation = scene.effects.rotation && gammaBr > 0;
        const Scene::Range r = scene.owned();
        for (std::size_t i = r.begin; i < r.end; ++i) {
            p.force[i] -= gammaB * p.vel[i];
            if (rotation) p.torque[i] -= (gammaBr * p.radius[i] * p.radius[i]) * p.angVel[i];
        }
    }
    void save(StateWriter& w) const override;
    void load(StateReader& r) override;
};

}  // namespace healdem

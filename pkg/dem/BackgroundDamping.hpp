// BackgroundDamping: viscous drag on every particle against the background (Herbst & Luding
// 2008 Sect. 2.4): f_i -= γb v_i, q_i -= γbr a_i² ω_i (the torque only when rotation is active).
#pragma once
#include "../core/Engine.hpp"
#include "../core/Fields.hpp"
#include "../core/Scene.hpp"

namespace healdem {

#define BACKGROUND_DAMPING_FIELDS(F)                                                                   \
    F(Real, gammaB, 2e-4, "mg/µs", valid::atLeast(0), Param, "translational background viscosity γb") \
    F(Real, gammaBr, 5e-5, "mg/µs", valid::atLeast(0), Param, "rotational background viscosity γbr")

class BackgroundDamping : public Engine {
public:
    HEALDEM_FIELDS(BackgroundDamping, BACKGROUND_DAMPING_FIELDS)

    std::string name() const override { return "BackgroundDamping"; }
    void validate() const { checkFields(*this, "BackgroundDamping."); }
    void declare(const Scene&, Effects& fx) const override;
    // A pure dashpot on the lightest sphere (γb) and on its rotation (γbr, with rotation).
    void oscillators(const Scene& scene, std::vector<Oscillator>& b) const override;
    void start(Scene&) override { validate(); }
    bool shared() const override { return true; }
    void action(Scene& scene) override {
        Particles& p = scene.particles;
        const bool rotation = scene.effects.rotation && gammaBr > 0;
        const Scene::Range r = scene.owned();
        // Raw pointers: through the vectors each store made the loop reload their data pointers.
        Vector3r *const force = p.force.data(), *const torque = p.torque.data();
        const Vector3r *const vel = p.vel.data(), *const angVel = p.angVel.data();
        const Real* const radius = p.radius.data();
        for (std::size_t i = r.begin; i < r.end; ++i) {
            force[i] -= gammaB * vel[i];
            if (rotation) torque[i] -= (gammaBr * radius[i] * radius[i]) * angVel[i];
        }
    }
    void save(StateWriter& w) const override;
    void load(StateReader& r) override;
};

}  // namespace healdem

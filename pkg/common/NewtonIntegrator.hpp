// NewtonIntegrator: leapfrog for every particle (pkg/common/Leapfrog.hpp), translation always,
// rotation only when the scene's effects say torques can arise.
#pragma once
#include <vector>

#include "../core/Engine.hpp"
#include "../core/Scene.hpp"
#include "Leapfrog.hpp"

namespace healdem {

class NewtonIntegrator : public Engine {
public:
    std::string name() const override { return "NewtonIntegrator"; }
    // 1/m and 1/I once per run (masses do not change while it runs): no division per step.
    void start(Scene& scene) override {
        const Particles& p = scene.particles;
        invMass_.resize(p.size());
        invInertia_.resize(p.size());
        for (std::size_t i = 0; i < p.size(); ++i) {
            invMass_[i] = 1 / p.mass[i];
            invInertia_[i] = 1 / p.inertia(i);
        }
    }
    void reorder(const std::vector<std::int32_t>& from) override {
        permute(invMass_, from);
        permute(invInertia_, from);
    }
    bool shared() const override { return true; }
    void action(Scene& scene) override {
        Particles& p = scene.particles;
        const Real dt = scene.dt;
        const bool rotation = scene.effects.rotation;
        const Scene::Range r = scene.owned();
        // Raw pointers: through the vectors each store made the loop reload their data pointers.
        Vector3r *const pos = p.pos.data(), *const vel = p.vel.data(), *const angVel = p.angVel.data();
        const Vector3r *const force = p.force.data(), *const torque = p.torque.data();
        const Real *const invMass = invMass_.data(), *const invInertia = invInertia_.data();
        for (std::size_t i = r.begin; i < r.end; ++i) {
            leapfrogTranslate(pos[i], vel[i], force[i], invMass[i], dt);
            if (rotation) leapfrogRotate(angVel[i], torque[i], invInertia[i], dt);
        }
    }

private:
    std::vector<Real> invMass_, invInertia_;
};

}  // namespace healdem

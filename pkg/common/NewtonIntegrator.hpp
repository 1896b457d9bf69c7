// NewtonIntegrator: leapfrog for every particle (pkg/common/Leapfrog.hpp), translation always,
// rotation only when the scene's effects say torques can arise.
#pragma once
#include "../core/Engine.hpp"
#include "../core/Scene.hpp"
#include "Leapfrog.hpp"

namespace healdem {

class NewtonIntegrator : public Engine {
public:
    std::string name() const override { return "NewtonIntegrator"; }
    void action(Scene& scene) override {
        Particles& p = scene.particles;
        const long n = static_cast<long>(p.size());
        const Real dt = scene.dt;
        const bool rotation = scene.effects.rotation;
#pragma omp parallel for schedule(static) num_threads(scene.threads) if (parallelWorth(scene, p.size()))
        for (long i = 0; i < n; ++i) {
            leapfrogTranslate(p.pos[i], p.vel[i], p.force[i], 1 / p.mass[i], dt);
            if (rotation) leapfrogRotate(p.angVel[i], p.torque[i], 1 / p.inertia(i), dt);
        }
    }
};

}  // namespace healdem

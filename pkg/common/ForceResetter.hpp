// ForceResetter: zero every particle's force and torque at the start of a step.
#pragma once
#include "../core/Engine.hpp"
#include "../core/Scene.hpp"

namespace healdem {

class ForceResetter : public Engine {
public:
    std::string name() const override { return "ForceResetter"; }
    void action(Scene& scene) override {
        Particles& p = scene.particles;
        const long n = static_cast<long>(p.size());
        const bool rotation = scene.effects.rotation;
#pragma omp parallel for schedule(static) num_threads(scene.threads) if (parallelWorth(scene, p.size()))
        for (long i = 0; i < n; ++i) {
            p.force[i].setZero();
            if (rotation) p.torque[i].setZero();
        }
    }
};

}  // namespace healdem

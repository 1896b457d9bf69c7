// ForceResetter: zero every particle's force and torque at the start of a step (each thread its own).
#pragma once
#include "../core/Engine.hpp"
#include "../core/Scene.hpp"

namespace healdem {

class ForceResetter : public Engine {
public:
    std::string name() const override { return "ForceResetter"; }
    bool shared() const override { return true; }
    void action(Scene& scene) override {
        Particles& p = scene.particles;
        const bool rotation = scene.effects.rotation;
        const Scene::Range r = scene.owned();
        for (std::size_t i = r.begin; i < r.end; ++i) {
            p.force[i].setZero();
            if (rotation) p.torque[i].setZero();
        }
    }
};

}  // namespace healdem

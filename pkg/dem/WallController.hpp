// WallController: moves every wall by its mode once the step's contact forces are known.
//   fixed:     velocity 0;
//   pressure:  a massive wall, m_w a = p(t) A - load along its inward normal (A: current face
//              area, load: the contact forces pushing it out), integrated by leapfrog like the
//              particles;
//   motion:    position x(t + Δt) from its schedule, velocity the step's difference quotient.
#pragma once
#include "../core/Engine.hpp"
#include "../core/Scene.hpp"

namespace healdem {

class WallController : public Engine {
public:
    std::string name() const override { return "WallController"; }
    void action(Scene& scene) override {
        const Real t = scene.time, dt = scene.dt;
        for (Wall& w : scene.walls) {
            switch (w.mode) {
                case WallMode::Fixed: w.velocity = 0; break;
                case WallMode::Pressure: {
                    const Real push = w.pressure(t) * w.area - w.load;  // along the inward normal
                    const Real inwardVelocity = w.velocity * w.inwardSign() + push / w.mass * dt;
                    w.velocity = inwardVelocity * w.inwardSign();
                    w.position += w.velocity * dt;
                    break;
                }
                case WallMode::Motion: {
                    const Real next = w.motion(t + dt);
                    w.velocity = (next - w.position) / dt;
                    w.position = next;
                    break;
                }
            }
        }
    }
};

}  // namespace healdem

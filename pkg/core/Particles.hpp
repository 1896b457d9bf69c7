// Particle storage: contiguous arrays (structure of arrays), so that the step loop streams
// through memory and Python sees each array as a numpy view without copying.
#pragma once
#include <cstdint>
#include <vector>

#include "Math.hpp"

namespace healdem {

struct Particles {
    std::vector<Vector3r> pos;      // centre [mm] (never wrapped into a periodic cell)
    std::vector<Vector3r> vel;      // velocity [mm/µs] (at the half step, leapfrog)
    std::vector<Vector3r> angVel;   // angular velocity [1/µs]
    std::vector<Vector3r> force;    // total force of the current step [1e3 N]
    std::vector<Vector3r> torque;   // total torque of the current step [1e3 N mm]
    std::vector<Real> radius;       // [mm]
    std::vector<Real> mass;         // ρ 4/3 π a³ [mg]
    std::vector<Real> kc;           // current adhesion stiffness (healing raises it) [mg/µs²]
    std::vector<std::uint8_t> healed;  // 1 once healed
    std::vector<std::int32_t> material;  // index into Scene::materials

    std::size_t size() const { return pos.size(); }
    void resize(std::size_t n) {
        pos.resize(n, Vector3r::Zero());
        vel.resize(n, Vector3r::Zero());
        angVel.resize(n, Vector3r::Zero());
        force.resize(n, Vector3r::Zero());
        torque.resize(n, Vector3r::Zero());
        radius.resize(n, 0);
        mass.resize(n, 0);
        kc.resize(n, 0);
        healed.resize(n, 0);
        material.resize(n, 0);
    }
    Real inertia(std::size_t i) const { return Real(0.4) * mass[i] * radius[i] * radius[i]; }  // 2/5 m a²
};

}  // namespace healdem

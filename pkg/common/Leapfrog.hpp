// Second-order explicit integration (leapfrog, as YADE's NewtonIntegrator): velocities live at
// half steps, v(t+Δt/2) = v(t-Δt/2) + F(t)/m Δt, then x(t+Δt) = x(t) + v(t+Δt/2) Δt.
// Symplectic for position-dependent forces, so an undamped elastic contact conserves energy to
// O(Δt²) with no drift.
#pragma once
#include "../core/Math.hpp"

namespace healdem {

HEALDEM_INLINE void leapfrogTranslate(Vector3r& x, Vector3r& v, const Vector3r& force, Real invMass, Real dt) {
    v += force * (invMass * dt);
    x += v * dt;
}

// Spheres: isotropic inertia, so the angular velocity needs no orientation.
HEALDEM_INLINE void leapfrogRotate(Vector3r& w, const Vector3r& torque, Real invInertia, Real dt) {
    w += torque * (invInertia * dt);
}

}  // namespace healdem

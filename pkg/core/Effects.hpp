// The physical effects a scene has, derived when a run starts from what its engines declare
// (Engine::declare: the contact law from its materials, particles and walls, the background
// damping, a healing engine's reachable kc). ARCHITECTURE.md "Pay only for the effects a scene
// has": the contact kernel and every engine are chosen or specialised for this set.
#pragma once
#include <string>

#include "Math.hpp"

namespace healdem {

class Scene;

struct Effects {
    bool adhesion = false;             // some particle kc > 0, wall kc > 0, or an engine raises kc
    bool pairAdhesion = false;         // the particle pairs': some particle kc > 0, or an engine raises kc
    bool friction = false;             // some contact has μ > 0 and (kt > 0 or γt > 0)
    bool normalViscosity = false;      // some γn > 0
    bool tangentialViscosity = false;  // friction and some γt > 0
    bool backgroundDamping = false;    // a BackgroundDamping engine with γb > 0 or γbr > 0
    bool rotation = false;             // torques can arise: friction
    Real kcReachable = 0;              // largest kc an engine can give a particle (healing: kSH)

    // "adhesion friction ... rotation" or "none" ("wall-adhesion" where only walls are adhesive)
    std::string describe() const;
    bool covers(const Effects& o) const;    // every effect of o is on here (and kcReachable >= o's)
    Effects united(const Effects& o) const; // the effects of both
};

// What the scene's engines declare, in list order; a reachable kc > 0 means adhesion.
Effects deriveEffects(const Scene& scene);

}  // namespace healdem

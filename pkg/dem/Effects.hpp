// The physical effects a scene has, derived when a run starts (ARCHITECTURE.md "Pay only for the
// effects a scene has"), and the compile-time effect sets the contact kernel is specialised for.
#pragma once
#include <string>

#include "../core/Math.hpp"

namespace healdem {

class Scene;

struct Effects {
    bool adhesion = false;             // some particle kc > 0, wall kc > 0, or an engine raises kc
    bool friction = false;             // some contact has μ > 0 and (kt > 0 or γt > 0)
    bool normalViscosity = false;      // some γn > 0
    bool tangentialViscosity = false;  // friction and some γt > 0
    bool backgroundDamping = false;    // a BackgroundDamping engine with γb > 0 or γbr > 0
    bool rotation = false;             // torques can arise: friction
    Real kcReachable = 0;              // largest kc an engine can give a particle (healing: kSH)

    std::string describe() const;  // "adhesion friction ... rotation" or "none"
    bool covers(const Effects& o) const;    // every effect of o is on here (and kcReachable >= o's)
    Effects united(const Effects& o) const; // the effects of both
};

// Effects of the scene's particles, walls and engines (engines add theirs via Engine::declare).
Effects deriveEffects(const Scene& scene);

// Compile-time effect set of a specialised contact kernel.
template <bool A, bool F, bool VN, bool VT>
struct EffectSet {
    static constexpr bool adhesion = A;
    static constexpr bool friction = F;
    static constexpr bool normalViscosity = VN;
    static constexpr bool tangentialViscosity = F && VT;
};

}  // namespace healdem

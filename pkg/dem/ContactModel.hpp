// What Luding's contact law brings to a scene, declared by the InteractionLoop that runs it
// (Engine::declare, Engine::oscillators): the effects its materials, particles and walls give,
// and the branches that bound the time step (MODEL.md "Time-step guidance").
#pragma once
#include <vector>

#include "../core/Effects.hpp"
#include "../core/TimeStep.hpp"

namespace healdem {

class Scene;

void declareContactEffects(const Scene& scene, Effects& fx);
// The lightest sphere pair's k2, kc and (with friction) kt with rotation; each wall's k2 against
// the lightest sphere (with the wall's mass in pressure mode) and its kc_wall.
void contactOscillators(const Scene& scene, std::vector<Oscillator>& b);

}  // namespace healdem

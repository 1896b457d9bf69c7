// Engine: one entry of the scene's engine list (YADE's vocabulary), run once per step in order.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "Math.hpp"

namespace healdem {

class Scene;
class StateWriter;
class StateReader;
struct Effects;
struct Oscillator;

class Engine {
public:
    virtual ~Engine() = default;
    // The scene whose runs this engine serves (Scene::id): engines cache per-scene data when a
    // run starts (reference positions, inverse masses, thread plans), so one engine object can
    // serve one scene only. Set at its first start; 0 before.
    std::uint64_t owner = 0;
    virtual std::string name() const = 0;
    // What this engine brings into the scene's physics: its effects (the contact law's from the
    // materials and walls, background damping, the kc a healing engine can reach) and the
    // oscillators that bound the time step (pkg/core/TimeStep.hpp). The scene knows the physics
    // only through these.
    virtual void declare(const Scene&, Effects&) const {}
    virtual void oscillators(const Scene&, std::vector<Oscillator>&) const {}
    // Called when a run starts (after the scene has been validated): derive what the step needs.
    virtual void start(Scene&) {}
    // Called inside a run, in a serial part, after Python ran (Scene::recheck): take up what it
    // may have changed (the effect set, wall constants).
    virtual void recheck(Scene&) {}
    // The scene's particles were put in another order (Scene::reorder: new r = old from[r]; a run
    // keeps them in spatial order, doc/threads.md "Spatial order"): an engine that keeps data per
    // particle across steps or runs puts it in the same order.
    virtual void reorder(const std::vector<std::int32_t>& /*from*/) {}
    // Inside a run, on thread 0 while the others wait: the number of threads that step changed
    // (Scene: fewer while the machine is crowded). An engine that keeps per-thread counters takes
    // the others' from thread 0's, which alone stepped meanwhile.
    virtual void teamChanged(Scene&) {}
    virtual void action(Scene& scene) = 0;
    // Threads: with several, Scene::run keeps one parallel region for the whole run. A shared
    // engine's action is called on every thread and works on the particles that thread owns
    // (Scene::owned), synchronising with Scene::barrier / Scene::serial; it must not throw (its
    // checks belong in start(), its failures in a Scene::serial part), and it must not read
    // scene.time, scene.step or the walls' loads (updated on one thread without a barrier). Any
    // other engine runs on one thread between barriers.
    virtual bool shared() const { return false; }
    // The columns this engine gives a Recorder that asks for them (Recorder(energy=True): the
    // EnergyTracker's), and their values now, appended in that order.
    virtual std::vector<std::string> recordColumns() const { return {}; }
    virtual void recordValues(std::vector<Real>&) const {}
    // Parameters and state, for state files (pkg/core/StateFile.hpp).
    virtual void save(StateWriter&) const {}
    virtual void load(StateReader&) {}
};

// A default-constructed engine of the named type (for state files), or nullptr if unknown.
// Defined next to the list of all engines, pkg/dem/Factory.cpp.
std::shared_ptr<Engine> makeEngine(const std::string& name);

}  // namespace healdem

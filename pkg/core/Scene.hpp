// Scene: particles, materials, walls, the optional periodic cell, the contact store and the
// engine list; `run` executes the engine list step after step in C++.
#pragma once
#include <algorithm>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "ContactStore.hpp"
#include "Effects.hpp"
#include "Engine.hpp"
#include "Material.hpp"
#include "Particles.hpp"
#include "SpatialOrder.hpp"
#include "Team.hpp"
#include "Wall.hpp"

namespace healdem {

// Contact history of one wall with every particle (index = particle), and the particles that may
// touch it before the collider looks again (its Verlet list: ascending, each with the normal
// force of its contact in the last step, 0 when not touching).
struct WallContacts {
    std::vector<Real> deltaMax;
    std::vector<Vector3r> xi;  // empty unless the scene has friction
    std::vector<std::int32_t> near;
    std::vector<Real> nearLoad;    // per entry of `near`: the contact's normal force this step
    std::vector<char> nearContact; // per entry of `near`: δmax > 0 after this step (a contact)
    std::vector<ContactStep> steps;  // per particle while contacts.logSteps (ContactStore.hpp)

    // The entries [first, last) of `near` whose particles are in [begin, end) (a thread's share).
    void nearPart(std::size_t begin, std::size_t end, std::size_t& first, std::size_t& last) const {
        const auto b = std::lower_bound(near.begin(), near.end(), static_cast<std::int32_t>(begin));
        first = static_cast<std::size_t>(b - near.begin());
        last = static_cast<std::size_t>(std::lower_bound(b, near.end(), static_cast<std::int32_t>(end)) - near.begin());
    }
};

struct PeriodicCell {
    bool enabled = false;
    Vector3r size = Vector3r::Zero();  // edge lengths of the axis-aligned cell, origin 0 [mm]
};

// A run that reached a state it cannot go on from (a non-finite position, a particle outside the
// walls): raised at the step it was found, the scene left as it was at that step.
struct UnstableRunError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

class Scene {
public:
    // Room for all six walls up front: a Wall reference (Python: scene.wall("x+")) stays valid
    // when walls are replaced by set_box.
    Scene() : id(nextId()) { walls.reserve(6); }
    Scene(const Scene&) = delete;
    Scene& operator=(const Scene&) = delete;
    const std::uint64_t id;  // unique in the process: which scene an engine serves (Engine::owner)

    std::vector<std::shared_ptr<const Material>> materials;  // immutable copies (addMaterial)
    Particles particles;
    std::vector<Wall> walls;                 // at most one per (axis, side)
    std::vector<WallContacts> wallContacts;  // parallel to walls
    PeriodicCell cell;
    ContactStore contacts;
    std::vector<std::shared_ptr<Engine>> engines;

    Real dt = 0;        // [µs]; 0: the recommended dt (TimeStep.hpp), fixed when the next run starts
    Real time = 0;      // [µs]
    long step = 0;
    int threads = 1;
    bool forceDt = false;  // run even if dt is above the stability bound (with a warning)
    Effects effects;       // derived when a run starts
    Vector3r boxAtForces = Vector3r::Zero();  // box edges when the last forces were computed

    // Add n spheres of material `mat`; positions (n×3), radii (n), optional velocities. Returns
    // the index of the first one. Mass and kc from the material (Material::sphereMass, startKc). The
    // history of every contact, wall contacts included, is kept. Arrays held by views
    // (viewAnchor) are left to them: the scene goes on with copies.
    std::size_t addSpheres(const std::vector<Vector3r>& pos, const std::vector<Real>& radii, int mat,
                           const std::vector<Vector3r>& vel = {});
    int addMaterial(const Material& m);  // validated, then kept as a copy; returns its index
    // Six walls at the faces of the box [lo, hi] (replacing any walls).
    void setBox(const Vector3r& lo, const Vector3r& hi, Real mu, Real kc);
    Wall& wall(const std::string& name);
    int wallIndex(int axis, int side) const;  // -1 if absent
    void setPeriodic(const Vector3r& size);

    // Box edge along an axis: distance between the two walls, else the periodic length, else 0.
    Real boxLength(int axis) const;

    // Run `steps` steps (or until `stop` returns true, checked every `checkEvery` steps).
    // Validates the scene first and throws std::invalid_argument on bad input.
    void run(long steps, const std::function<bool()>& stop = {}, long checkEvery = 1);

    void validate() const;    // every check that does not depend on the engines
    // Whether the particles were placed or moved by hand (positions, radii, count) since the last
    // run ended. The checks of a placed configuration (virgin overlaps beyond δ*) and
    // InteractionLoop's adopt_overlaps apply to such a configuration only, never to one a run
    // left, so that a run split in parts gives the numbers of one whole run.
    bool placedByHand() const { return placement() != settled; }
    std::uint64_t placement() const;
    std::uint64_t settled = 0;  // placement() when the last run ended (kept in state files)
    bool running() const { return running_; }

    // Python's numpy views of the particle arrays point into `particles`. A view holds the
    // anchor this returns; while one is held, addSpheres moves the arrays the views show into it
    // (where they stay, at the same address) and goes on with copies, so that no view ever
    // points into freed memory. A view taken before an addSpheres thus shows the particles as
    // they were then and no longer reaches the scene (doc/engine.md "Particles").
    std::shared_ptr<Particles> viewAnchor();

    // The first particle at fault in a state a run left, if any: a non-finite position, or a
    // centre on or beyond a wall. Returns false if none.
    bool findUnstable(std::size_t& i, std::string& what) const;
    // A run's stop with UnstableRunError: particle i `what` ("has a non-finite position"), with
    // the step, the time, its state and the likely cause.
    [[noreturn]] void unstable(std::size_t i, const std::string& what) const;
    std::vector<std::string> messages;  // what the last start said (effects line, warnings)
    std::function<void(const std::string&)> log;  // where messages go (Python: print)

    void start();  // validate, derive effects, check dt and the engine list, start engines

    // A run keeps the particles in an order of its own (the Collider's spatial order, doc/threads.md
    // "Spatial order"); whenever Python can see the scene (between runs, in the until callback)
    // they are in the user's order. reorder puts particle from[r] at r: every particle array (in
    // place, so that numpy views stay live), the wall contacts, the contact store and each
    // engine's per-particle data (Engine::reorder).
    void reorder(const Reorder& from);
    // The user's index of the particle at storage index i (the same outside a run).
    std::size_t userIndex(std::size_t i) const { return user_.empty() ? i : static_cast<std::size_t>(user_[i]); }
    // Inside a run, after Python ran (the until callback), what it may have changed: effects it
    // switched on (a kc raised from 0, a friction coefficient, ...) take effect from the next step
    // (the kernel is never narrowed inside a run); a wall's new mode (its default mass, a motion
    // schedule that must start where the wall is); dt against the stability bound. Radii,
    // masses and materials, which the engines cache when a run starts, must not change: throws.
    void recheck();

    // Inside a run: the calling thread's number, the team size (1 outside a parallel run), the
    // particles [begin, end) it owns, a barrier for the team, and `fn` run once, on thread 0,
    // between barriers; serial() returns false (on every thread) once a run has been halted,
    // e.g. by an exception in such a part (rethrown when the run ends). Every engine integrates,
    // resets and damps the particles their thread owns, the same ones whose pair forces it sums
    // (InteractionLoop sets the shares), so a particle's data stays in one core's cache.
    struct Range {
        std::size_t begin, end;
    };
    int rank() const;
    int team() const { return team_.size(); }
    Range owned() const;
    void barrier() const;
    bool serial(const std::function<void()>& fn);
    // Thread t owns particles [share[t], share[t+1]); set when a run starts (equal shares) and by
    // the InteractionLoop in a serial part (balanced by its work).
    std::vector<std::size_t> share;
    // Times a run went on with one thread because the machine was crowded (Crowding.hpp).
    long crowdedDrops() const { return team_.crowdedDrops(); }

private:
    static std::uint64_t nextId();
    void checkEngineOrder() const;
    void claimEngines();
    void checkWallMotion() const;
    void setDefaultWallMasses();
    void sizeHistory();  // contact and wall-contact history for the particles and `effects`
    std::uint64_t fingerprint() const;  // of the per-particle data engines cache at start
    void say(const std::string& m);
    void runSteps(long steps, const std::function<bool()>& poll, long checkEvery);
    void startRun();         // start() without putting the particles back in the user's order
    void restoreUserOrder(); // the particles in the user's order, the run's order kept in parked_
    void shareEqually(int team);  // shares of n/team particles each
    std::string lastEffectsLine_;
    std::weak_ptr<Particles> anchor_;
    Reorder user_;    // per storage index: the user's index (empty: the user's order)
    Reorder parked_;  // the run's order while the until callback runs
    std::uint64_t fixed_ = 0;  // fingerprint() when the run started
    Team team_;  // the run's threads (Team.hpp)
    bool running_ = false;
};

// Default mass of a pressure-controlled wall: the mass of one layer of particles,
// M_total / N^(1/3) (doc/engine.md "Walls").
Real defaultWallMass(Real totalMass, std::size_t n);

}  // namespace healdem

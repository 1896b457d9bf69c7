#include "Scene.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "Hash.hpp"
#include "TimeStep.hpp"
#include "Validate.hpp"

namespace healdem {

namespace {
// Structure (particles, walls, materials, the engine list) is fixed while a run lasts: the
// engines sized their per-particle and per-wall data when it started.
void refuseWhileRunning(const Scene& s, const char* what) {
    if (s.running())
        throw std::logic_error(std::string(what) + " is not possible during a run (from its until callback): "
                               "stop the run (until returns True), change the scene, then run again");
}
}  // namespace

int Scene::addMaterial(const Material& m) {
    refuseWhileRunning(*this, "add_material");
    m.validate();
    materials.push_back(m.copy());
    return static_cast<int>(materials.size()) - 1;
}

std::size_t Scene::addSpheres(const std::vector<Vector3r>& pos, const std::vector<Real>& radii, int mat,
                              const std::vector<Vector3r>& vel) {
    refuseWhileRunning(*this, "add_spheres");
    if (materials.empty())
        throw std::invalid_argument("add_spheres: the scene has no material yet; call add_material first");
    if (mat < 0 || mat >= static_cast<int>(materials.size()))
        invalid("material", mat, "the index of an added material (0.." + std::to_string(materials.size() - 1) + ")");
    if (radii.size() != pos.size())
        throw std::invalid_argument("radii: got " + std::to_string(radii.size()) + " values for " +
                                    std::to_string(pos.size()) + " positions");
    if (!vel.empty() && vel.size() != pos.size())
        throw std::invalid_argument("velocities: got " + std::to_string(vel.size()) + " rows for " +
                                    std::to_string(pos.size()) + " positions");
    for (std::size_t k = 0; k < pos.size(); ++k) {
        requireFiniteAt("positions", k, pos[k], "mm");
        requirePositiveAt("radii", k, radii[k], "mm");
        if (!vel.empty()) requireFiniteAt("velocities", k, vel[k], "mm/µs");
    }
    if (auto held = anchor_.lock()) {  // views show the current arrays: leave those to them
        Particles copy = particles;
        std::swap(*held, particles);
        particles = std::move(copy);
        anchor_.reset();
    }
    const std::size_t first = particles.size();
    particles.resize(first + pos.size());
    const Material& m = *materials[mat];
    for (std::size_t k = 0; k < pos.size(); ++k) {
        const std::size_t i = first + k;
        particles.pos[i] = pos[k];
        if (!vel.empty()) particles.vel[i] = vel[k];
        particles.radius[i] = radii[k];
        particles.mass[i] = m.sphereMass(radii[k]);
        particles.kc[i] = m.startKc();
        particles.material[i] = mat;
    }
    // The new particles touch no wall yet; every existing wall contact keeps its history.
    for (WallContacts& wc : wallContacts) {
        wc.deltaMax.resize(particles.size(), 0);
        if (!wc.xi.empty()) wc.xi.resize(particles.size(), Vector3r::Zero());
    }
    return first;
}

std::shared_ptr<Particles> Scene::viewAnchor() {
    std::shared_ptr<Particles> held = anchor_.lock();
    if (!held) anchor_ = held = std::make_shared<Particles>();
    return held;
}

void Scene::setBox(const Vector3r& lo, const Vector3r& hi, Real mu, Real kc) {
    refuseWhileRunning(*this, "set_box");
    if (cell.enabled)  // refused here, not at every later run: nothing would undo the cell
        throw std::invalid_argument("set_box: the scene is periodic (set_periodic), and walls and a periodic cell "
                                    "cannot be combined; make a new Scene for a box");
    requireFinite("box lo", lo, "mm");
    requireFinite("box hi", hi, "mm");
    std::vector<Wall> fresh;
    for (int a = 0; a < 3; ++a) {
        if (!(hi[a] > lo[a])) invalid(std::string("box hi[") + "xyz"[a] + "]", hi[a], "> lo = " + withUnit(lo[a], "mm"), "mm");
        for (int side : {-1, 1}) {
            Wall w;
            w.axis = a;
            w.side = side;
            w.position = side < 0 ? lo[a] : hi[a];
            w.mu = mu;
            w.kc = kc;
            w.validate();
            fresh.push_back(w);
        }
    }
    walls = fresh;
    WallContacts none;
    none.deltaMax.assign(particles.size(), 0);
    wallContacts.assign(walls.size(), none);
}

int Scene::wallIndex(int axis, int side) const {
    for (std::size_t k = 0; k < walls.size(); ++k)
        if (walls[k].axis == axis && walls[k].side == side) return static_cast<int>(k);
    return -1;
}

Wall& Scene::wall(const std::string& name) {
    int axis, side;
    parseWallName(name, axis, side);
    const int k = wallIndex(axis, side);
    if (k < 0) throw std::invalid_argument("wall '" + name + "': this scene has no such wall (use set_box)");
    return walls[k];
}

void Scene::setPeriodic(const Vector3r& size) {
    refuseWhileRunning(*this, "set_periodic");
    if (!walls.empty())  // refused here, not at every later run: nothing would remove the walls
        throw std::invalid_argument("set_periodic: the scene has walls (set_box), and walls and a periodic cell "
                                    "cannot be combined; make a new Scene for a periodic cell");
    for (int a = 0; a < 3; ++a) requirePositive(std::string("periodic cell size[") + "xyz"[a] + "]", size[a], "mm");
    cell.enabled = true;
    cell.size = size;
}

Real Scene::boxLength(int axis) const {
    if (axis < 0 || axis > 2) invalid("axis", axis, "0, 1 or 2 (x, y, z)");
    const int lo = wallIndex(axis, -1), hi = wallIndex(axis, 1);
    if (lo >= 0 && hi >= 0) return walls[hi].position - walls[lo].position;
    return cell.enabled ? cell.size[axis] : 0;
}

void Scene::validate() const {
    if (particles.size() == 0) throw std::invalid_argument("empty scene: add spheres before running");
    requireDt(dt);
    requireFinite("time", time, "µs");
    if (threads < 1) invalid("threads", threads, ">= 1");
    for (const auto& m : materials) m->validate();
    const Particles& p = particles;
    for (std::size_t i = 0; i < p.size(); ++i) {
        requireFiniteAt("pos", i, p.pos[i], "mm");
        requireFiniteAt("vel", i, p.vel[i], "mm/µs");
        requireFiniteAt("angvel", i, p.angVel[i], "1/µs");
        requirePositiveAt("radius", i, p.radius[i], "mm");
        requirePositiveAt("mass", i, p.mass[i], "mg");
        requireNonNegativeAt("kc", i, p.kc[i], "mg/µs²");
        if (cell.enabled)  // image shifts of 32 bits: any two particles at most 2^30 cells apart
            for (int a = 0; a < 3; ++a)
                if (!(std::abs(p.pos[i][a]) < Real(1 << 29) * cell.size[a]))
                    invalid(rowName("pos", i) + "[" + std::to_string(a) + "]", p.pos[i][a],
                            "within 2^29 periodic cells of the origin", "mm");
        if (p.material[i] < 0 || p.material[i] >= static_cast<int>(materials.size()))
            invalid(rowName("material", i), p.material[i], "an index of scene.materials");
    }
    for (std::size_t k = 0; k < walls.size(); ++k) {
        const Wall& w = walls[k];
        w.validate();
        if (wallIndex(w.axis, w.side) != static_cast<int>(k))
            throw std::invalid_argument("wall " + w.name() + " is defined twice");
        if (cell.enabled)
            throw std::invalid_argument("wall " + w.name() + ": walls and a periodic cell cannot be combined");
        for (std::size_t i = 0; i < p.size(); ++i) {
            const Real d = (p.pos[i][w.axis] - w.position) * w.inwardSign();
            if (!(d > 0)) {
                std::ostringstream s;
                s.precision(10);
                s << "particle " << i << " at " << p.pos[i].transpose() << " is outside wall " << w.name()
                  << " (position " << w.position << "): every centre must lie inside the walls";
                throw std::invalid_argument(s.str());
            }
        }
    }
    for (int a = 0; a < 3; ++a) {
        const int lo = wallIndex(a, -1), hi = wallIndex(a, 1);
        if (lo >= 0 && hi >= 0 && !(walls[hi].position > walls[lo].position))
            throw std::invalid_argument(std::string("walls ") + "xyz"[a] + "-/+ cross: the + wall must be above the - wall");
    }
}

void Scene::say(const std::string& m) {
    messages.push_back(m);
    if (log) log(m);
}

std::uint64_t Scene::nextId() {
    static std::atomic<std::uint64_t> last{0};
    return ++last;
}

bool Scene::findUnstable(std::size_t& i, std::string& what) const {
    // The lowest user index at fault, whatever order the run keeps.
    const Particles& p = particles;
    const Reorder storageOf = inverse(user_);
    auto at = [&](std::size_t u) { return storageOf.empty() ? u : static_cast<std::size_t>(storageOf[u]); };
    for (std::size_t u = 0; u < p.size(); ++u)
        if (!isFinite(p.pos[i = at(u)])) {
            what = "has a non-finite position";
            return true;
        }
    for (std::size_t u = 0; u < p.size(); ++u) {
        i = at(u);
        for (const Wall& w : walls)
            if (!((p.pos[i][w.axis] - w.position) * w.inwardSign() > 0)) {
                what = "has crossed wall " + w.name() + " (at " + withUnit(w.position, "mm") + ", moving at " +
                       withUnit(w.velocity, "mm/µs") + ")";
                return true;
            }
    }
    return false;
}

void Scene::claimEngines() {
    for (const auto& e : engines)
        if (e->owner != 0 && e->owner != id)
            throw std::invalid_argument("engines: this " + e->name() + " already serves another scene (engines keep "
                                        "per-scene data); give each scene engines of its own, e.g. "
                                        "healdem." + e->name() + "()");
    for (const auto& e : engines) e->owner = id;
}

void Scene::start() {
    try {
        startRun();
    } catch (...) {
        restoreUserOrder();
        throw;
    }
    restoreUserOrder();
}

void Scene::startRun() {
    messages.clear();
    // A state a run left (not placed by hand) that is not finite or has left the walls became
    // unstable in the last step of that run: the same error as inside a run.
    std::size_t bad;
    std::string what;
    if (!placedByHand() && particles.size() > 0 && findUnstable(bad, what)) unstable(bad, what);
    validate();
    checkEngineOrder();
    effects = deriveEffects(*this);
    if (dt == 0) {  // the scene's own: fixed now, for every later run
        const TimeStepInfo ts = estimateTimeStep(*this);
        dt = ts.dtRecommended;
        if (std::isinf(dt))
            throw std::invalid_argument("dt: no engine of the list bounds the time step (an InteractionLoop does): "
                                        "set scene.dt");
        say("healdem: dt = " + withUnit(dt, "µs") + " (the recommended dt: " + ts.recommendedBy + ")");
    }
    sizeHistory();
    setDefaultWallMasses();
    checkWallMotion();
    const std::string line = "healdem: active effects: " + effects.describe() + " (" + std::to_string(threads) +
                             " thread" + (threads > 1 ? "s" : "") + ")";
    if (line != lastEffectsLine_) say(line);  // printed when a run starts with a new set
    lastEffectsLine_ = line;
    checkTimeStep(*this, forceDt, [this](const std::string& m) { say(m); });
    claimEngines();
    contacts.logSteps = false;  // until an EnergyTracker asks
    for (auto& e : engines) e->start(*this);
    fixed_ = fingerprint();
}

void Scene::sizeHistory() {
    if (contacts.tangential != effects.friction) contacts.setTangential(effects.friction);  // virgin springs
    wallContacts.resize(walls.size());
    for (WallContacts& wc : wallContacts) {
        wc.deltaMax.resize(particles.size(), 0);
        if (effects.friction) wc.xi.resize(particles.size(), Vector3r::Zero());
        if (!effects.friction) wc.xi.clear();
    }
}

void Scene::setDefaultWallMasses() {
    const Real totalMass = orderFreeSum(particles.mass);  // the same for any particle order
    for (Wall& w : walls)
        if (w.mode == WallMode::Pressure && w.mass == 0) w.mass = defaultWallMass(totalMass, particles.size());
}

void Scene::checkWallMotion() const {
    // A prescribed motion must start where the wall stands, or the wall would jump in one step
    // (with the velocity of that jump entering its contacts). A run that ends leaves a moving
    // wall exactly at x(time), so continuing runs pass. A fixed wall has no velocity.
    Real aMean = 0;
    for (Real a : particles.radius) aMean += a / static_cast<Real>(particles.size());
    for (const Wall& w : walls) {
        if (w.mode == WallMode::Fixed && w.velocity != 0)  // its contacts would feel a motion that never happens
            throw std::invalid_argument("wall " + w.name() + ": velocity = " + withUnit(w.velocity, "mm/µs") +
                                        ", but the wall is fixed, which does not move; set its velocity to 0, or "
                                        "move it with set_motion or set_pressure");
        if (w.mode != WallMode::Motion) continue;
        const Real x = w.motion(time);
        if (std::abs(x - w.position) > 1e-6 * aMean)
            throw std::invalid_argument("wall " + w.name() + ": its motion schedule gives x(t = " + withUnit(time, "µs") +
                                        ") = " + withUnit(x, "mm") + " but the wall stands at " +
                                        withUnit(w.position, "mm") + ": a schedule must start where the wall is "
                                        "(e.g. Schedule.cosine(base=wall.position, ..., t0=scene.time)), else the "
                                        "wall jumps " + withUnit(x - w.position, "mm") + " in one step");
    }
}

namespace {
// FNV-1a over the bytes of some arrays, one after the other.
struct Hash {
    std::uint64_t h = kFnvOffset;
    template <class T>
    Hash& add(const std::vector<T>& v) {
        h = fnv1a(v.data(), v.size() * sizeof(T), h);
        return *this;
    }
};
}  // namespace

std::uint64_t Scene::fingerprint() const {
    // What the engines cache per particle when a run starts.
    return Hash().add(particles.radius).add(particles.mass).add(particles.material).h;
}

std::uint64_t Scene::placement() const {
    std::vector<Real> wallAt;
    for (const Wall& w : walls) wallAt.insert(wallAt.end(), {Real(w.axis), Real(w.side), w.position});
    return Hash().add(particles.pos).add(particles.radius).add(wallAt).h;
}

void Scene::recheck() {
    if (fingerprint() != fixed_)
        throw std::logic_error("particle radii, masses or materials were changed during a run (from its until "
                               "callback): they are fixed while a run lasts; stop the run (until returns True), "
                               "change them, then run again");
    setDefaultWallMasses();  // a wall switched to pressure mode
    checkWallMotion();       // a wall given a motion
    checkEngineOrder();      // ... which needs a WallController
    for (const Wall& w : walls) w.validate();
    for (std::size_t i = 0; i < particles.size(); ++i) requireNonNegativeAt("kc", userIndex(i), particles.kc[i], "mg/µs²");
    requireDt(dt);
    if (dt == 0) dt = estimateTimeStep(*this).dtRecommended;
    const Effects now = deriveEffects(*this);
    if (!effects.covers(now)) {
        effects = effects.united(now);
        sizeHistory();  // tangential springs, if friction came on
        say("healdem: effects switched on at step " + std::to_string(step) + ": " + effects.describe());
    }
    checkTimeStep(*this, forceDt, {});  // the warnings were given when the run started
    for (auto& e : engines) e->recheck(*this);
}

void Scene::checkEngineOrder() const {
    // One step is ForceResetter -> Collider -> InteractionLoop -> BackgroundDamping ->
    // WallController -> NewtonIntegrator (doc/engine.md "One step"); Recorders anywhere.
    const std::string example =
        " (e.g. [ForceResetter(), Collider(), InteractionLoop(), BackgroundDamping(), WallController(), "
        "NewtonIntegrator()])";
    if (engines.empty()) throw std::invalid_argument("engines: the list is empty; a run needs an engine list" + example);
    auto count = [&](const char* kind) {
        return std::count_if(engines.begin(), engines.end(), [&](const auto& e) { return e->name() == kind; });
    };
    auto where = [&](const char* kind) {
        for (std::size_t k = 0; k < engines.size(); ++k)
            if (engines[k]->name() == kind) return static_cast<long>(k);
        return -1L;
    };
    for (std::size_t a = 0; a < engines.size(); ++a)
        for (std::size_t b = a + 1; b < engines.size(); ++b)
            if (engines[a] == engines[b])
                throw std::invalid_argument("engines: the same " + engines[a]->name() + " is at places " +
                                            std::to_string(a) + " and " + std::to_string(b) +
                                            " of the list; it would act twice a step (give each place its own engine)");
    for (const char* kind : {"ForceResetter", "Collider", "InteractionLoop", "BackgroundDamping", "WallController",
                             "NewtonIntegrator", "HealingEngine", "EnergyTracker"})
        if (count(kind) > 1)
            throw std::invalid_argument(std::string("engines: ") + std::to_string(count(kind)) + " " + kind +
                                        "s; a step needs exactly one (each would act once more per step)");
    const long reset = where("ForceResetter"), collider = where("Collider"), loop = where("InteractionLoop"),
               damping = where("BackgroundDamping"), controller = where("WallController"),
               newton = where("NewtonIntegrator"), healing = where("HealingEngine"), energy = where("EnergyTracker");
    if (newton < 0) throw std::invalid_argument("engines: no NewtonIntegrator: nothing would move the particles" + example);
    if (reset < 0)
        throw std::invalid_argument("engines: no ForceResetter: forces would add up from step to step" + example);
    if (loop >= 0 && collider < 0) throw std::invalid_argument("engines: an InteractionLoop needs a Collider before it");
    if (healing >= 0 && loop < 0)
        throw std::invalid_argument("engines: a HealingEngine needs an InteractionLoop before it (it reads the contact "
                                    "forces of the step)");
    auto order = [&](long a, long b, const std::string& first, const std::string& second, const std::string& why) {
        if (a >= 0 && b >= 0 && a > b)
            throw std::invalid_argument("engine order: " + first + " must come before " + second + " (" + why + ")");
    };
    order(reset, loop, "ForceResetter", "InteractionLoop", "it would erase the contact forces");
    order(reset, damping, "ForceResetter", "BackgroundDamping", "it would erase the damping forces");
    order(collider, loop, "the Collider", "InteractionLoop", "the loop works on the collider's pairs");
    order(loop, newton, "InteractionLoop", "NewtonIntegrator", "the particles would move on last step's forces");
    order(damping, newton, "BackgroundDamping", "NewtonIntegrator", "its forces would be erased unused");
    order(loop, controller, "InteractionLoop", "WallController", "the walls would move on last step's loads");
    order(loop, healing, "InteractionLoop", "HealingEngine", "it detects damage from the forces of the step");
    order(newton, energy, "NewtonIntegrator", "EnergyTracker", "it needs the step's new velocities");
    for (const Wall& w : walls)
        if (w.mode != WallMode::Fixed && controller < 0)
            throw std::invalid_argument("engines: wall " + w.name() + " is " +
                                        (w.mode == WallMode::Pressure ? "pressure-controlled" : "in prescribed motion") +
                                        " but there is no WallController to move it");
}

void Scene::unstable(std::size_t i, const std::string& what) const {
    const Particles& p = particles;
    std::ostringstream s;
    s.precision(6);
    s << "the run became unstable at step " << step << " (t = " << time << " µs): particle " << userIndex(i) << " " << what
      << "; its position (" << p.pos[i].transpose() << ") mm, velocity (" << p.vel[i].transpose()
      << ") mm/µs, radius " << p.radius[i] << " mm. ";
    const TimeStepInfo ts = estimateTimeStep(*this);
    if (dt > ts.dtStable) {
        s << "Likely cause: dt = " << dt << " µs is above the stability bound " << ts.dtStable << " µs set by "
          << ts.stiffest << " (run with force_dt = True); lower dt to about " << ts.dtRecommended << " µs. ";
    } else {
        s << "Likely cause: a contact or wall pushed harder than dt = " << dt << " µs resolves (stability bound "
          << ts.dtStable << " µs, set by " << ts.stiffest << "): a steep adhesive branch (large kc, kSH or "
          << "kc_wall), a wall driven too fast or too hard, or an overlap far beyond delta*; lower dt or the load. ";
    }
    s << "The scene is left at this step: scene.save(path) keeps it for inspection.";
    throw UnstableRunError(s.str());
}

void Scene::run(long steps, const std::function<bool()>& poll, long checkEvery) {
    if (steps < 0) invalid("steps", steps, ">= 0");
    if (checkEvery < 1) invalid("check_every", checkEvery, ">= 1");
    if (running_) throw std::logic_error("Scene.run called while the scene is running (from its until callback?)");
    try {
        startRun();
    } catch (...) {
        restoreUserOrder();
        throw;
    }
    running_ = true;
    struct Done {
        bool& running;
        ~Done() { running = false; }
    } done{running_};
    if (share.size() != static_cast<std::size_t>(threads) + 1 || share.back() != particles.size()) shareEqually(threads);
    try {  // every exit of a run passes here (Team.hpp)
        team_.run(threads, [&](int size) { if (size != threads) shareEqually(size); },
                  [&](int) { runSteps(steps, poll, checkEvery); });
    } catch (...) {
        running_ = false;
        restoreUserOrder();
        settled = placement();
        throw;
    }
    running_ = false;
    restoreUserOrder();
    settled = placement();  // what a run left is no placement of the user's (Scene::placedByHand)
    // The last step's state is checked like every other (the collider checks it at the next step).
    std::size_t bad;
    std::string what;
    if (steps > 0 && findUnstable(bad, what)) unstable(bad, what);
}

void Scene::runSteps(long steps, const std::function<bool()>& poll, long checkEvery) {
    const int me = team_.rank();
    const bool several = team_.size() > 1;  // the region's threads, before crowding may park some
    const auto changed = [&] {
        for (auto& e : engines) e->teamChanged(*this);
    };
    for (long s = 0; s < steps && !team_.halted(); ++s) {
        if (several && s % Crowding::kWindow == 0 && !team_.regroup(me, s, changed)) return;
        for (auto& e : engines) {
            if (e->shared()) {
                e->action(*this);
            } else {
                serial([&] { e->action(*this); });
            }
            if (team_.halted()) return;
        }
        // time and step are only read in serial parts and between runs.
        if (rank() == 0) {
            time += dt;
            ++step;
        }
        if (poll && (s + 1) % checkEvery == 0)
            serial([&] {
                // Python sees the user's order; the run goes on in its own.
                restoreUserOrder();
                const bool stop = poll();
                reorder(parked_);
                if (stop) {
                    team_.halt();
                } else {
                    recheck();  // what Python may have changed, from the next step on
                }
            });
    }
}

void Scene::reorder(const Reorder& from) {
    if (from.empty()) return;  // no order of the run's (a scene without a Collider)
    // Inside a run, the fingerprint of what the engines cached follows the order (a change made
    // before it still shows).
    const bool unchanged = running_ && fingerprint() == fixed_;
    Particles& p = particles;
    permute(p.pos, from);
    permute(p.vel, from);
    permute(p.angVel, from);
    permute(p.force, from);
    permute(p.torque, from);
    permute(p.radius, from);
    permute(p.mass, from);
    permute(p.kc, from);
    permute(p.healed, from);
    permute(p.material, from);
    const Reorder to = inverse(from);
    for (WallContacts& wc : wallContacts) {
        permute(wc.deltaMax, from);
        permute(wc.xi, from);
        for (std::int32_t& i : wc.near) i = to[i];
        std::sort(wc.near.begin(), wc.near.end());
    }
    contacts.renumber(to);
    Reorder user(from.size());
    bool identity = true;
    for (std::size_t r = 0; r < from.size(); ++r) {
        user[r] = static_cast<std::int32_t>(userIndex(from[r]));
        identity = identity && user[r] == static_cast<std::int32_t>(r);
    }
    user_ = identity ? Reorder() : std::move(user);
    for (auto& e : engines) e->reorder(from);
    if (unchanged) fixed_ = fingerprint();
}

void Scene::restoreUserOrder() {
    parked_ = user_;
    if (!user_.empty()) reorder(inverse(user_));
}

void Scene::shareEqually(int team) {
    const std::size_t n = particles.size();
    share.resize(team + 1);
    for (int t = 0; t <= team; ++t) share[t] = n * t / team;
}

int Scene::rank() const { return team_.rank(); }

Scene::Range Scene::owned() const {
    if (team_.size() == 1) return {0, particles.size()};
    const int t = team_.rank();
    return {share[t], share[t + 1]};
}

void Scene::barrier() const { team_.barrier(); }

bool Scene::serial(const std::function<void()>& fn) { return team_.serial(fn); }

Real defaultWallMass(Real totalMass, std::size_t n) { return totalMass / std::cbrt(static_cast<Real>(n)); }

}  // namespace healdem

#include "Scene.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "../dem/Effects.hpp"
#include "../dem/TimeStep.hpp"
#include "Validate.hpp"

namespace healdem {

int Scene::addMaterial(const HealMat& m) {
    m.validate();
    materials.push_back(m);
    return static_cast<int>(materials.size()) - 1;
}

std::size_t Scene::addSpheres(const std::vector<Vector3r>& pos, const std::vector<Real>& radii, int mat,
                              const std::vector<Vector3r>& vel) {
    if (mat < 0 || mat >= static_cast<int>(materials.size()))
        invalid("material", mat, "the index of an added material (0.." + std::to_string(materials.size()) + ")");
    if (radii.size() != pos.size())
        throw std::invalid_argument("radii: got " + std::to_string(radii.size()) + " values for " +
                                    std::to_string(pos.size()) + " positions");
    if (!vel.empty() && vel.size() != pos.size())
        throw std::invalid_argument("velocities: got " + std::to_string(vel.size()) + " rows for " +
                                    std::to_string(pos.size()) + " positions");
    for (std::size_t k = 0; k < pos.size(); ++k) {
        requireFiniteAt("positions", k, pos[k]);
        requirePositiveAt("radii", k, radii[k]);
        if (!vel.empty()) requireFiniteAt("velocities", k, vel[k]);
    }
    const std::size_t first = particles.size();
    particles.resize(first + pos.size());
    const HealMat& m = materials[mat];
    for (std::size_t k = 0; k < pos.size(); ++k) {
        const std::size_t i = first + k;
        particles.pos[i] = pos[k];
        if (!vel.empty()) particles.vel[i] = vel[k];
        particles.radius[i] = radii[k];
        particles.mass[i] = m.density * sphereVolume(radii[k]);
        particles.kc[i] = m.kc;
        particles.material[i] = mat;
    }
    for (WallContacts& wc : wallContacts) wc = WallContacts();  // resized at the next start
    return first;
}

void Scene::setBox(const Vector3r& lo, const Vector3r& hi, Real mu, Real kc) {
    requireFinite("box lo", lo);
    requireFinite("box hi", hi);
    std::vector<Wall> fresh;
    for (int a = 0; a < 3; ++a) {
        if (!(hi[a] > lo[a])) invalid(std::string("box hi[") + "xyz"[a] + "]", hi[a], "> lo = " + std::to_string(lo[a]));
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
    wallContacts.assign(walls.size(), WallContacts());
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
    for (int a = 0; a < 3; ++a) requirePositive(std::string("periodic cell size[") + "xyz"[a] + "]", size[a]);
    cell.enabled = true;
    cell.size = size;
}

Real Scene::boxLength(int axis) const {
    const int lo = wallIndex(axis, -1), hi = wallIndex(axis, 1);
    if (lo >= 0 && hi >= 0) return walls[hi].position - walls[lo].position;
    return cell.enabled ? cell.size[axis] : 0;
}

void Scene::validate() const {
    if (particles.size() == 0) throw std::invalid_argument("empty scene: add spheres before running");
    requirePositive("dt", dt);
    requireFinite("time", time);
    if (threads < 1) invalid("threads", threads, ">= 1");
    for (const HealMat& m : materials) m.validate();
    const Particles& p = particles;
    for (std::size_t i = 0; i < p.size(); ++i) {
        requireFiniteAt("pos", i, p.pos[i]);
        requireFiniteAt("vel", i, p.vel[i]);
        requireFiniteAt("angvel", i, p.angVel[i]);
        requirePositiveAt("radius", i, p.radius[i]);
        requirePositiveAt("mass", i, p.mass[i]);
        requireNonNegativeAt("kc", i, p.kc[i]);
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

void Scene::start() {
    messages.clear();
    validate();
    effects = deriveEffects(*this);
    if (contacts.tangential != effects.friction) contacts.setTangential(effects.friction);
    wallContacts.resize(walls.size());
    for (WallContacts& wc : wallContacts) {
        if (wc.deltaMax.size() != particles.size()) wc = WallContacts{std::vector<Real>(particles.size(), 0), {}};
        if (effects.friction && wc.xi.size() != particles.size()) wc.xi.assign(particles.size(), Vector3r::Zero());
        if (!effects.friction) wc.xi.clear();
    }
    Real totalMass = 0;
    for (Real m : particles.mass) totalMass += m;
    for (Wall& w : walls)
        if (w.mode == WallMode::Pressure && w.mass == 0) w.mass = defaultWallMass(totalMass, particles.size());
    const std::string line = "healdem: active effects: " + effects.describe() + " (" + std::to_string(threads) +
                             " thread" + (threads > 1 ? "s" : "") + ")";
    if (line != lastEffectsLine_) say(line);  // printed when a run starts with a new set
    lastEffectsLine_ = line;
    checkTimeStep(*this, forceDt, [this](const std::string& m) { say(m); });
    checkEngineOrder();
    for (auto& e : engines) e->start(*this);
}

void Scene::checkEngineOrder() const {
    auto where = [&](const std::string& kind) {
        for (std::size_t k = 0; k < engines.size(); ++k)
            if (engines[k]->name().find(kind) != std::string::npos) return static_cast<long>(k);
        return -1L;
    };
    const long reset = where("ForceResetter"), collider = where("Collider"), loop = where("InteractionLoop"),
               newton = where("NewtonIntegrator");
    // Each InteractionLoop plans the threads' shares of the particles: two would disagree.
    if (std::count_if(engines.begin(), engines.end(), [](const auto& e) { return e->name() == "InteractionLoop"; }) > 1)
        throw std::invalid_argument("engines: more than one InteractionLoop (one loop holds all the functors)");
    auto order = [&](long a, long b, const std::string& first, const std::string& second) {
        if (a >= 0 && b >= 0 && a > b)
            throw std::invalid_argument("engine order: " + first + " must come before " + second);
    };
    if (loop >= 0 && reset < 0) throw std::invalid_argument("engines: an InteractionLoop needs a ForceResetter before it");
    if (loop >= 0 && collider < 0) throw std::invalid_argument("engines: an InteractionLoop needs a collider before it");
    order(reset, loop, "ForceResetter", "InteractionLoop");
    order(collider, loop, "the collider", "InteractionLoop");
    order(loop, newton, "InteractionLoop", "NewtonIntegrator");
}

void Scene::run(long steps, const std::function<bool()>& poll, long checkEvery) {
    if (steps < 0) invalid("steps", static_cast<Real>(steps), ">= 0");
    if (checkEvery < 1) invalid("check_every", static_cast<Real>(checkEvery), ">= 1");
    if (running_) throw std::logic_error("Scene.run called while the scene is running (from its until callback?)");
    start();
    running_ = true;
    struct Done {
        bool& running;
        ~Done() { running = false; }
    } done{running_};
    if (share.size() != static_cast<std::size_t>(threads) + 1 || share.back() != particles.size()) shareEqually(threads);
    halted_ = false;
    error_ = nullptr;
    if (threads == 1) {
        runSteps(steps, poll, checkEvery);
    } else {
        // One parallel region for the whole run: a fork and join costs several µs here, a step
        // of a few thousand particles some tens (doc/performance.md).
#pragma omp parallel num_threads(threads)
        {
#pragma omp single
            {
                team_ = omp_get_num_threads();  // fewer than asked if OpenMP limits them
                if (team_ != threads) shareEqually(team_);
            }
            runSteps(steps, poll, checkEvery);
        }
        team_ = 1;
    }
    if (error_) std::rethrow_exception(error_);
}

void Scene::runSteps(long steps, const std::function<bool()>& poll, long checkEvery) {
    for (long s = 0; s < steps && !halted_; ++s) {
        for (auto& e : engines) {
            if (e->shared()) {
                e->action(*this);
            } else {
                serial([&] { e->action(*this); });
            }
            if (halted_) return;
        }
        // time and step are only read in serial parts and between runs.
        if (rank() == 0) {
            time += dt;
            ++step;
        }
        if (poll && (s + 1) % checkEvery == 0) serial([&] { halted_ = poll(); });
    }
}

void Scene::shareEqually(int team) {
    const std::size_t n = particles.size();
    share.resize(team + 1);
    for (int t = 0; t <= team; ++t) share[t] = n * t / team;
}

int Scene::rank() const { return team_ > 1 ? omp_get_thread_num() : 0; }

Scene::Range Scene::owned() const {
    if (team_ == 1) return {0, particles.size()};
    const int t = omp_get_thread_num();
    return {share[t], share[t + 1]};
}

void Scene::barrier() const {
    if (team_ > 1) {
#pragma omp barrier
    }
}

bool Scene::serial(const std::function<void()>& fn) {
    barrier();
    if (rank() == 0) {
        try {
            fn();
        } catch (...) {
            error_ = std::current_exception();
            halted_ = true;
        }
    }
    barrier();
    return !halted_;
}

Real defaultWallMass(Real totalMass, std::size_t n) { return totalMass / std::cbrt(static_cast<Real>(n)); }

}  // namespace healdem

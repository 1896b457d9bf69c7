#include "EnergyTracker.hpp"

#include <algorithm>

#include "../core/FieldState.hpp"
#include "BackgroundDamping.hpp"
#include "ContactTable.hpp"
#include "Ip2_HealMat_HealMat_HealPhys.hpp"

namespace healdem {

void EnergyTracker::start(Scene& s) {
    ContactStore& c = s.contacts;
    c.logSteps = true;
    c.steps.assign(c.size(), ContactStep{});
    for (WallContacts& wc : s.wallContacts) wc.steps.assign(s.particles.size(), ContactStep{});
    recheck(s);
}

void EnergyTracker::recheck(Scene& s) {
    gammaB_ = gammaBr_ = 0;
    for (const auto& e : s.engines)
        if (const auto* d = dynamic_cast<const BackgroundDamping*>(e.get())) gammaB_ = d->gammaB, gammaBr_ = d->gammaBr;
    remember(s);
}

void EnergyTracker::remember(const Scene& s) {
    vel_ = s.particles.vel;
    angVel_ = s.particles.angVel;
    wallVel_.resize(s.walls.size());
    for (std::size_t w = 0; w < s.walls.size(); ++w) wallVel_[w] = s.walls[w].velocity;
}

void EnergyTracker::reorder(const std::vector<std::int32_t>& from) {
    permute(vel_, from);
    permute(angVel_, from);
}

void EnergyTracker::reset() {
    EnergyTracker fresh;
    eachField([&](const FieldInfo&, auto member) { this->*member = fresh.*member; });
}

namespace {

struct Sums {
    Real walls = 0, elastic = 0, dashN = 0, dashT = 0, plastic = 0, friction = 0, healing = 0;

    // A contact that opened in this step: the law dropped its spring with the history, and the
    // spring's energy with it.
    void opened(ContactStep& r) {
        friction += r.released;
        r.released = 0;
    }
    // One contact's record of the step, its relative surface velocity of i against j now being
    // vRel (the new half-step velocities, along the step's normal) and its k'c now kcNow.
    void add(const ContactStep& r, const Vector3r& vRel, Real kcNow, Real dt) {
        const Real ddPlus = -r.normal.dot(vRel);  // δ̇⁺
        const Vector3r vtPlus = vRel + ddPlus * r.normal;
        dashN += r.fDashpot * (r.deltaDot + ddPlus) / 2 * dt;
        dashT += r.gammaT * r.vt.dot(r.vt + vtPlus) / 2 * dt;
        plastic += r.plastic;
        friction += r.slip;
        Real normal = r.stored + r.fHys * ddPlus * dt / 2;
        if (kcNow != r.kc) {
            // Healed after the forces: the same state on the new k'c (δmax kept: on the adhesive
            // branch lowering it changes neither force nor energy at fixed δ).
            HealPhys p{};
            p.k1 = r.k1, p.plasticSlope = r.slope;
            const Real line = r.k1 * r.delta + r.slope * r.deltaMax * (r.delta - r.deltaMax);
            const Real healed = storedNormalEnergy(r.delta, r.deltaMax, p, kcNow) +
                                std::max(line, -kcNow * r.delta) * ddPlus * dt / 2;
            healing += healed - normal;
            normal = healed;
        }
        elastic += normal + r.kt / 2 * r.xi.dot(r.xi + vtPlus * dt);
    }
};

}  // namespace

void EnergyTracker::action(Scene& s) {
    const Particles& p = s.particles;
    const Real dt = s.dt;
    const bool rotation = s.effects.rotation;
    Real damping = 0, kt = 0, kr = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        const Vector3r &v = p.vel[i], &vm = vel_[i];
        damping += gammaB_ * vm.dot(vm + v) / 2 * dt;
        kt += p.mass[i] * v.squaredNorm() / 2;
        if (!rotation) continue;
        const Vector3r &w = p.angVel[i], &wm = angVel_[i];
        kr += p.inertia(i) * w.squaredNorm() / 2;
        damping += gammaBr_ * p.radius[i] * p.radius[i] * wm.dot(wm + w) / 2 * dt;
    }
    Sums sum;
    ContactStore& c = s.contacts;
    for (std::size_t k = 0; k < c.steps.size(); ++k) {
        ContactStep& r = c.steps[k];
        if (!r.touching) {
            if (r.released != 0) sum.opened(r);
            continue;
        }
        const Vector3r vRel = p.vel[r.i] - p.vel[r.j] + cross(r.normal, r.armI * p.angVel[r.i] + r.armJ * p.angVel[r.j]);
        sum.add(r, vRel, contactKc(p.kc[r.i], p.kc[r.j]), dt);
    }
    for (std::size_t w = 0; w < s.walls.size(); ++w) {
        const Wall& wall = s.walls[w];
        WallContacts& wc = s.wallContacts[w];
        const Real uMean = (wallVel_[w] + wall.velocity) / 2;
        for (const std::int32_t i : wc.near) {
            ContactStep& r = wc.steps[i];
            if (!r.touching) {
                if (r.released != 0) sum.opened(r);
                continue;
            }
            const Vector3r vRel = wall.relativeVelocity(p.vel[i] + r.armI * cross(r.normal, p.angVel[i]));
            sum.add(r, vRel, r.kc, dt);  // walls never heal
            sum.walls += (r.fHys + r.fDashpot) * r.normal[wall.axis] * uMean * dt;
        }
    }
    ekinTrans = kt, ekinRot = kr, eElastic = sum.elastic;
    if (!started) {
        started = true;
        eReference = kt + kr + sum.elastic;
    } else {
        workWalls += sum.walls;
        dDamping += damping;
        dDashpotN += sum.dashN;
        dDashpotT += sum.dashT;
        dPlastic += sum.plastic;
        dFriction += sum.friction;
        eHealing += sum.healing;
    }
    energyResidual = eReference + workWalls + eHealing -
                     (ekinTrans + ekinRot + eElastic + dDashpotN + dDashpotT + dDamping + dPlastic + dFriction);
    remember(s);
}

std::vector<std::string> EnergyTracker::recordColumns() const {
    // The Recorder has the kinetic energies already (ekin_trans, ekin_rot: the same numbers).
    std::vector<std::string> names;
    eachField([&](const FieldInfo& f, auto member) {
        if constexpr (std::is_same_v<std::decay_t<decltype(this->*member)>, Real>)
            if (f.name().rfind("ekin_", 0) != 0) names.push_back(f.name());
    });
    return names;
}

void EnergyTracker::recordValues(std::vector<Real>& row) const {
    eachField([&](const FieldInfo& f, auto member) {
        if constexpr (std::is_same_v<std::decay_t<decltype(this->*member)>, Real>)
            if (f.name().rfind("ekin_", 0) != 0) row.push_back(this->*member);
    });
}

void EnergyTracker::save(StateWriter& w) const { saveFields(w, "energy_tracker", *this); }
void EnergyTracker::load(StateReader& r) { loadFields(r, "energy_tracker", *this); }

}  // namespace healdem

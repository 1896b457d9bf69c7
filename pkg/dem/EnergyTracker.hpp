// EnergyTracker: where the energy goes (YADE's O.trackEnergy, as an engine of the list). Placed
// after the NewtonIntegrator, it asks the InteractionLoop for a record of every contact's step
// (ContactStep: the scalar law, bit-identical to the batched one) and completes it with the new
// half-step velocities. Every term follows from the leapfrog's own identity: with v̄ the mean of
// the two half-step velocities, ΔK = Σ F·v̄ Δt exactly, so each force's share of the energy is
// its force times v̄ Δt (doc/energy.md):
//   work_walls   Σ f_n n·ū_w Δt over the wall contacts (ū_w the wall's mean velocity);
//   d_damping    γb v⁻·v̄ Δt (+ γbr a² ω⁻·ω̄ Δt), the background drag;
//   d_dashpot_n  γn δ̇⁻ δ̇̄ Δt, d_dashpot_t γt v_t⁻·v̄_t Δt;
//   d_plastic    the growth of δmax (InteractionLoop's contactStep), d_friction the slip;
//   e_healing    the jump of the stored energy when a contact's k'c changes (healing);
//   e_elastic    the contacts' stored energy at the half step, where K is: E(δ) + f_hys δ̇⁺ Δt/2
//                + kt |ξ|²/2 + kt ξ·v_t⁺ Δt/2 (the leapfrog's shadow of a spring: exact for a
//                linear one);
//   energy_residual = e_reference + work_walls + e_healing - (K + e_elastic + Σ d).
// The residual is rounding for linear springs and O(Δt²) per event where a step crosses a kink
// of the law (contact, δmax, δ*, the adhesive branch, Coulomb's limit) or the normal turns.
// Tracking starts at the end of the first step: e_reference is K + e_elastic there.
#pragma once
#include <vector>

#include "../core/Engine.hpp"
#include "../core/Fields.hpp"
#include "../core/Scene.hpp"

namespace healdem {

#define ENERGY_UNIT "mg mm²/µs²"
#define ENERGY_TRACKER_FIELDS(F)                                                                                   \
    F(bool, started, false, "", valid::any(), State, "the reference is set (tracking began)")                      \
    F(Real, eReference, 0, ENERGY_UNIT, valid::any(), State, "K + e_elastic when tracking began")                  \
    F(Real, workWalls, 0, ENERGY_UNIT, valid::any(), State, "work done by the walls on the particles")             \
    F(Real, ekinTrans, 0, ENERGY_UNIT, valid::any(), State, "translational kinetic energy (half-step velocities)")  \
    F(Real, ekinRot, 0, ENERGY_UNIT, valid::any(), State, "rotational kinetic energy (half-step velocities)")       \
    F(Real, eElastic, 0, ENERGY_UNIT, valid::any(), State, "energy stored in the contacts, normal and tangential")  \
    F(Real, dDashpotN, 0, ENERGY_UNIT, valid::any(), State, "dissipated by the normal dashpots")                   \
    F(Real, dDashpotT, 0, ENERGY_UNIT, valid::any(), State, "dissipated by the tangential dashpots")               \
    F(Real, dDamping, 0, ENERGY_UNIT, valid::any(), State, "dissipated by background damping")                     \
    F(Real, dPlastic, 0, ENERGY_UNIT, valid::any(), State, "dissipated by plastic hysteresis (growth of delta_max)") \
    F(Real, dFriction, 0, ENERGY_UNIT, valid::any(), State, "dissipated by sliding friction")                      \
    F(Real, eHealing, 0, ENERGY_UNIT, valid::any(), State, "stored energy changed by healing (kc jumps)")          \
    F(Real, energyResidual, 0, ENERGY_UNIT, valid::any(), State,                                                   \
      "e_reference + work_walls + e_healing - kinetic - e_elastic - dissipated")

class EnergyTracker : public Engine {
public:
    HEALDEM_FIELDS(EnergyTracker, ENERGY_TRACKER_FIELDS)

    std::string name() const override { return "EnergyTracker"; }
    void validate() const {}
    void start(Scene& scene) override;
    void recheck(Scene& scene) override;  // velocities or damping changed from Python
    void reorder(const std::vector<std::int32_t>& from) override;
    void action(Scene& scene) override;
    std::vector<std::string> recordColumns() const override;
    void recordValues(std::vector<Real>& row) const override;
    void save(StateWriter& w) const override;
    void load(StateReader& r) override;
    void reset();  // every total to 0: tracking begins again at the next step

private:
    void remember(const Scene& scene);  // the step's end velocities, the next step's v⁻
    std::vector<Vector3r> vel_, angVel_;  // v⁻, ω⁻: the half-step velocities the forces saw
    std::vector<Real> wallVel_;           // each wall's velocity the forces saw
    Real gammaB_ = 0, gammaBr_ = 0;       // the list's BackgroundDamping (0 without)
};

}  // namespace healdem

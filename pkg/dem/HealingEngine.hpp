// HealingEngine: local self-healing (Herbst & Luding 2008 Sect. 4, MODEL.md "Healing"). Every τD
// of simulated time (τD = 0: every step; never more than once a step) it sweeps the
// particle-particle contacts with the normal force f_n (dashpot included), δ and δ̇ the law
// computed in that very step (ContactStore::snapshot, filled by the InteractionLoop on the steps
// this engine asks for), and detects damage where both
//     f_n ≤ −α k'c δ   and   δ̇ < 0 (separating),
// k'c being the contact's kc before the sweep. Both particles of a detected contact get
// kc ← kSH, once: a healed particle is not healed again. Healing changes the particles' kc only
// (δmax and ξ untouched); the harmonic mean acts on existing contacts at the next step. Wall
// contacts never heal. Pre-emptive ("global") healing: every particle starts with kc = kSH.
//
// A shared engine: every thread counts the steps alike, and only a step that sweeps or asks for
// the next step's snapshot meets the others (a serial part); any other costs a counter, not a
// meeting of the threads. The sweeps fall every K = ceil(τD/Δt) steps (so τD is honoured in simulated time to within one
// step, and the schedule, kept in the state file, is the same for any thread count and across a
// save and resume).
#pragma once
#include "../core/Engine.hpp"
#include "../core/Fields.hpp"
#include "../core/Scene.hpp"

namespace healdem {

#define HEALING_ENGINE_FIELDS(F)                                                                             \
    F(Real, alpha, 0.9, "", valid::finite(), Param, "sensitivity α: damage where f_n <= -α k'c δ (any real)") \
    F(Real, tauD, 0.004, "µs", valid::atLeast(0, " (0: every step)"), Param, "detection interval τD")         \
    F(Real, kSh, 5, "mg/µs²", valid::atLeast(0), Param, "healed adhesion kSH given to both particles")        \
    F(bool, preemptive, false, "", valid::any(), Param,                                                      \
      "pre-emptive healing: every particle starts with kc = kSH (set when a run starts), no detection")       \
    F(long, sinceSweep, -1, "steps", valid::any(), State, "steps since the last sweep (-1: none yet)")        \
    F(long, detections, 0, "", valid::any(), State,                                                          \
      "contacts found damaged, counted at every sweep that finds them (the paper's damage detection events)") \
    F(long, events, 0, "", valid::any(), State, "detections that healed at least one particle not healed before")

class HealingEngine : public Engine {
public:
    HEALDEM_FIELDS(HealingEngine, HEALING_ENGINE_FIELDS)

    std::string name() const override { return "HealingEngine"; }
    void validate() const { checkFields(*this, "HealingEngine."); }
    // The adhesion it can reach (kSH), and normal viscosity: the kernels compute δ̇, which the
    // detection needs, only with it (with γn = 0 the force is the same).
    void declare(const Scene& scene, Effects& fx) const override;
    bool shared() const override { return true; }
    void start(Scene& scene) override;
    void teamChanged(Scene&) override {
        for (Count& c : counts_) c = counts_[0];
    }
    void action(Scene& scene) override;
    void save(StateWriter& w) const override;
    void load(StateReader& r) override;

    long interval(const Scene& scene) const;  // K: steps between sweeps
    // The detection criterion of one contact (a law snapshot), k'c the contact's kc.
    bool damaged(const NormalSnapshot& s, Real kcContact) const {
        return s.delta > 0 && s.deltaDot < 0 && s.fn <= -alpha * kcContact * s.delta;
    }

private:
    void sweep(Scene& scene);
    void request(Scene& scene, bool next);  // the law's values for the next step, or not
    // Per thread: sinceSweep as that thread counts it in a run (thread 0's is kept in the field).
    struct alignas(64) Count {
        long since = -1;
    };
    std::vector<Count> counts_;
};

// Healed fractions of the touching particle-particle contacts: with at least one healed partner
// (the paper's ξ) and with both.
struct HealedFractions {
    Real one = 0, two = 0;
    std::size_t contacts = 0;
};
HealedFractions healedFractions(const Scene& scene);

}  // namespace healdem

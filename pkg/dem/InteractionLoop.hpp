// InteractionLoop: for every candidate pair of the collider and every particle-wall pair,
// Ig2 (geometry) -> Ip2 (constants) -> Law2 (force, history), and the forces summed onto the
// particles and walls. The kernel is a template over the scene's effect set (pkg/dem/Effects.hpp),
// chosen when a run starts: a scene pays only for the physics it has.
//
// Determinism: pair forces are summed per particle in increasing pair index (the pairs sorted in
// the run's spatial order), whatever the thread count, and wall loads in particle order. One
// thread scatters in pair order; several share the pairs as ThreadPlan.hpp describes.
#pragma once
#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "../core/Engine.hpp"
#include "../core/Fields.hpp"
#include "../core/Scene.hpp"
#include "ContactModel.hpp"
#include "HealPhys.hpp"
#include "ThreadPlan.hpp"

namespace healdem {

#define INTERACTION_LOOP_FIELDS(F)                                                                              \
    F(bool, generalKernel, false, "", valid::any(), Param, "run the all-effects kernel whatever the scene has (for checks)") \
    F(bool, wallGeometry, true, "", valid::any(), ReadOnly, "an Ig2_Wall_Sphere_ScGeom functor was given (needed with walls)") \
    F(bool, adoptOverlaps, false, "", valid::any(), Param,                                                     \
      "start the virgin overlaps of a configuration placed by hand as contacts loaded to min(delta, delta*) instead of refusing them") \
    F(bool, vectorised, true, "", valid::any(), Param,                                                         \
      "with friction, the contacts' geometry and law a vector register of contacts at a time (false: one at a time; the same numbers)")

class InteractionLoop : public Engine {
public:
    // adoptOverlaps: a virgin contact overlapping by more than δ* in a configuration placed by
    // hand (Scene::placedByHand) is refused when a run starts (a placement error) unless this is
    // set: then every virgin overlap of it becomes a contact loaded to δmax = min(δ, δ*), e.g. for
    // a packing made by another code. Contacts a run makes always start virgin.
    HEALDEM_FIELDS(InteractionLoop, INTERACTION_LOOP_FIELDS)
    void validate() const {}
    // The contact law's effects and time-step branches (ContactModel.hpp).
    void declare(const Scene& s, Effects& fx) const override { declareContactEffects(s, fx); }
    void oscillators(const Scene& s, std::vector<Oscillator>& b) const override { contactOscillators(s, b); }

    std::string name() const override { return "InteractionLoop"; }
    bool shared() const override { return true; }
    void start(Scene& scene) override;
    // The wall constants (μ_wall may have changed) and the kernel of the scene's effect set.
    void recheck(Scene& scene) override;
    void teamChanged(Scene& scene) override;  // the wall relay's step counts: thread 0's
    void action(Scene& scene) override {
        (this->*kernel_)(scene);
        // Read and written by thread 0 only (checkNetwork, a serial part), and written once: a store
        // at every step would take the line holding it, and the loop's constants, from the other core.
        if (scene.rank() == 0 && firstStep_) firstStep_ = false;
    }
    void save(StateWriter& w) const override;
    void load(StateReader& r) override;

    std::string kernelName() const { return kernelName_; }
    long rebalances() const { return plan_.rebalances(); }  // times the shares were checked against the speeds

private:
    template <class Fx>
    void step(Scene& scene);
    template <class Fx>
    void walls(Scene& scene);  // wallForces with the wall contacts' effect set
    template <class Fx>
    void wallForces(Scene& scene);
    void sumWallLoads(Scene& scene);  // on every thread, after its wall contacts
    void checkInitialOverlaps(Scene& scene) const;
    // A new contact list: dt against the network's bound (NetworkBound.hpp) unless force_dt;
    // refuses the run's first step (std::invalid_argument), stops a later one (UnstableRunError).
    void checkNetwork(const Scene& scene) const;
    void refreshPairConstants(const Scene& scene);  // all of them (one thread)
    void sizePairConstants(const Scene& scene);
    void setPairConstants(const Scene& scene, std::size_t k0, std::size_t k1);  // of pairs [k0, k1)
    void pairConstants(const Scene& scene, std::size_t k, Real& deltaStar, Real& slope, Vector3r* shift) const;
    void mirrorEntries(const Scene& scene);  // in the serial part of a new plan

    using Kernel = void (InteractionLoop::*)(Scene&);
    Kernel kernel_ = nullptr;
    std::string kernelName_;
    std::size_t nMat_ = 0;
    std::int32_t onlyMaterial_ = -1;      // the material of every particle of this run, or -1
    std::vector<HealPhys> unitPhys_;      // per material pair, for a12 = 1 (Ip2; δf left NaN)
    std::vector<HealPhys> unitWallPhys_;  // per (wall, material), for a12 = 1
    // δ* and (k2-k1)/δ* of each candidate pair (they depend on its a12) and its image offset,
    // valid for pair list `pairVersion_`: spares the scalar law two divisions per contact and step
    // (the batched law computes them from the radii, two divisions a batch, cheaper than staging).
    std::vector<Real> pairDeltaStar_, pairSlope_;
    std::vector<Vector3r> pairShift_;  // periodic image offset shift ⊙ L of each pair
    std::uint64_t pairVersion_ = ~std::uint64_t(0);

    bool firstStep_ = false;           // the run's first step is to come
    ThreadPlan plan_;                  // several threads: shares, cross entries, halo
    // Per cross entry (ThreadPlan.hpp), for j's owner: its copy of the pair's history (δmax, ξ)
    // and the pair's constants, as of plan `mirrored_`.
    std::vector<Real> entryDeltaMax_, entryDeltaStar_, entrySlope_;
    std::vector<Vector3r> entryXi_, entryShift_;
    std::uint64_t mirrored_ = 0;
    // The walls' loads, summed in particle order across the threads without a serial part
    // (sumWallLoads): thread t adds its part of each wall's Verlet list to the running sums that
    // thread t - 1 published for the step, and the last thread sets the walls' loads. Two slots,
    // alternating by step: a thread a step ahead never overwrites what the next still reads.
    struct alignas(64) WallRelay {
        std::atomic<std::uint64_t> published{0};  // the last step whose sums this thread has set
        std::uint64_t step = 0;                   // this thread's steps in the run
        std::vector<Real> sum[2];                 // per wall: the loads up to this thread's last entry
        std::vector<int> count[2];                // and the contacts
    };
    std::unique_ptr<WallRelay[]> relay_;
};

}  // namespace healdem

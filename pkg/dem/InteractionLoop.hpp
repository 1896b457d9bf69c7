// InteractionLoop: for every candidate pair of the collider and every particle-wall pair,
// Ig2 (geometry) -> Ip2 (constants) -> Law2 (force, history), and the forces summed onto the
// particles and walls. The kernel is a template over the scene's effect set (pkg/dem/Effects.hpp),
// chosen when a run starts: a scene pays only for the physics it has.
//
// Determinism: pair forces are summed per particle in increasing pair index, whatever the thread
// count, and wall loads in particle order. One thread scatters in pair order. With several,
// thread t owns the particles [share[t], share[t+1]) (Scene::share, balanced by work) and
// computes the pairs whose i it owns; a pair whose j belongs to a later thread (a cross pair)
// is computed first, in the order j's owner needs it, from j's data packed by j's owner (a
// halo), and its j side handed over through a record, published as it goes. Each thread thus
// reads and writes only its own particles, apart from the halo and the records.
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

namespace healdem {

#define INTERACTION_LOOP_FIELDS(F)                                                                              \
    F(bool, generalKernel, false, "", valid::any(), Param, "run the all-effects kernel whatever the scene has (for checks)") \
    F(bool, wallGeometry, true, "", valid::any(), ReadOnly, "an Ig2_Wall_Sphere_ScGeom functor was given (needed with walls)") \
    F(bool, adoptOverlaps, false, "", valid::any(), Param,                                                     \
      "start the virgin overlaps of a configuration placed by hand as contacts loaded to min(delta, delta*) instead of refusing them")

// What a cross pair leaves: computed by i's owner, which keeps i's side and hands j's side to j's
// owner. j's side is added as force[j] -= f, torque[j] -= minusQj: subtracting +0 changes no
// number (not even -0), so a pair that does not touch hands over zeros and needs no flag, and
// x - (-q) is exactly x + q, the one-thread addition.
struct CrossSideI {
    Vector3r f, qi;  // force and torque on i
    bool touching;
};
struct CrossSideJ {
    Vector3r f, minusQj;  // force on i (j gets -f) and minus the torque on j; zeros if not touching
};
struct CrossHalo {
    Vector3r pos, vel, angVel;  // j's, packed by j's owner for i's owner
};
// A j side that had to wait for j's cross entries (see CrossIntake in InteractionLoop.cpp).
struct Deferred {
    std::int32_t j;
    std::uint32_t seq;
    Vector3r f, tj;
    bool operator>(const Deferred& o) const { return j > o.j || (j == o.j && seq > o.seq); }
};

// What a thread has published this step, each as generation << 32 | bound: of the cross entries
// it computes, those below `done` are done; of the halo slots it packs, those below `packed`.
struct alignas(64) CrossProgress {
    std::atomic<std::uint64_t> done{0}, packed{0};
};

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
    void action(Scene& scene) override { (this->*kernel_)(scene); }
    void save(StateWriter& w) const override;
    void load(StateReader& r) override;

    std::string kernelName() const { return kernelName_; }
    long rebalances() const { return rebalances_; }  // times the shares were checked against the speeds

private:
    template <class Fx>
    void step(Scene& scene);
    template <class Fx>
    void wallForces(Scene& scene);
    void sumWallLoads(Scene& scene);
    void checkInitialOverlaps(Scene& scene) const;
    void refreshPairConstants(const Scene& scene);

    using Kernel = void (InteractionLoop::*)(Scene&);
    Kernel kernel_ = nullptr;
    std::string kernelName_;
    std::size_t nMat_ = 0;
    std::vector<HealPhys> unitPhys_;      // per material pair, for a12 = 1 (Ip2; δf left NaN)
    std::vector<HealPhys> unitWallPhys_;  // per (wall, material), for a12 = 1
    // δ* and (k2-k1)/δ* of each candidate pair (they depend on its a12) and its image offset,
    // valid for pair list `pairVersion_`: spares the law two divisions per contact and step.
    std::vector<Real> pairDeltaStar_, pairSlope_;
    std::vector<Vector3r> pairShift_;  // periodic image offset shift ⊙ L of each pair
    std::uint64_t pairVersion_ = ~std::uint64_t(0);

    // Several threads (InteractionLoop.cpp, planBlocks). Cross entries e: the cross pairs sorted
    // by (j, i), the order in which j's owner adds their j sides.
    struct alignas(64) Lane {
        std::uint64_t generation = 0;      // steps run by this thread since the plan (the same on all)
        double waited = 0;                 // seconds waiting in this step
        std::vector<std::uint64_t> seen;   // the last `done` read from each thread
        std::vector<std::uint64_t> seenPacked;  // the last `packed` read from each thread
        std::vector<Deferred> later;             // j sides kept until j's entries are in
    };
    // What each thread did since the last rebalance, across plans (a rebuild re-plans, often
    // every few steps): steps, planned work done, seconds in this loop, and of them waiting.
    struct alignas(64) Meter {
        std::uint64_t steps = 0;
        double work = 0, busy = 0, waited = 0;
    };
    void planBlocks(Scene& scene);
    void rebalance(Scene& scene);
    std::vector<Meter> meters_;  // per thread
    long rebalances_ = 0;
    int planTeam_ = 0;
    std::uint64_t planVersion_ = ~std::uint64_t(0);
    std::vector<double> fraction_;           // per thread: its target share of the work
    std::vector<double> planWork_;           // per thread: the work (pair weights) it has in the plan
    std::vector<std::size_t> blockPair_;     // first pair of each thread's block (+ end)
    std::vector<std::int32_t> crossSlot_;    // per pair: its cross entry, or -1
    std::vector<std::int32_t> entryPair_;    // per entry: its pair
    std::vector<std::int32_t> entryJ_;       // per entry: its j
    std::vector<std::int32_t> entryOwner_;   // per entry: the thread that computes it (owner of i)
    std::vector<std::int32_t> entryJOwner_;  // per entry: the thread that packs its halo and adds its j side
    std::vector<std::int32_t> entryHalo_;    // per entry: its slot in the halo (one per distinct j)
    std::vector<std::int32_t> haloJ_;        // per halo slot: its particle
    std::vector<std::size_t> haloFirst_;     // per thread: the halo slots it packs [first[t], first[t+1])
    std::vector<std::size_t> entryFirst_;    // per thread: its entries as j's owner [first[t], first[t+1])
    std::vector<std::vector<std::int32_t>> produce_;  // per thread: the entries it computes, ascending
    std::vector<CrossSideI> crossI_;         // per entry: i's side, for i's owner
    std::vector<CrossSideJ> crossJ_;         // per entry: j's side, for j's owner
    std::vector<CrossHalo> halo_;            // per halo slot
    std::unique_ptr<CrossProgress[]> progress_;  // per thread
    std::vector<Lane> lanes_;                // per thread
    std::vector<char> crossed_;              // per thread: a centre on or beyond a wall this step
};

}  // namespace healdem

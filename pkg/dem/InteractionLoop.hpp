// InteractionLoop: for every candidate pair of the collider and every particle-wall pair,
// Ig2 (geometry) -> Ip2 (constants) -> Law2 (force, history), and the forces summed onto the
// particles and walls. The kernel is a template over the scene's effect set (pkg/dem/Effects.hpp),
// chosen when a run starts: a scene pays only for the physics it has.
//
// Determinism: pair forces are summed per particle in increasing pair index, whatever the thread
// count (one thread scatters in pair order; several split the pairs into blocks by i and compute
// the pairs crossing between blocks first, so that each block can be summed in the same order),
// and wall loads are summed in particle order.
#pragma once
#include <string>
#include <vector>

#include "../core/Engine.hpp"
#include "../core/Scene.hpp"
#include "HealPhys.hpp"

namespace healdem {

class InteractionLoop : public Engine {
public:
    bool generalKernel = false;  // run the all-effects kernel whatever the scene has (for tests)
    bool wallGeometry = true;    // an Ig2_Wall_Sphere_ScGeom functor was given (needed with walls)
    // A virgin contact overlapping by more than δ* when a run starts is refused (a placement
    // error) unless this is set: then every virgin overlap becomes a contact loaded to
    // δmax = min(δ, δ*), e.g. for a packing made by another code.
    bool adoptOverlaps = false;

    std::string name() const override { return "InteractionLoop"; }
    void start(Scene& scene) override;
    void action(Scene& scene) override { (this->*kernel_)(scene); }
    void save(StateWriter& w) const override;
    void load(StateReader& r) override;

    std::string kernelName() const { return kernelName_; }

private:
    template <class Fx>
    void step(Scene& scene);
    template <class Fx>
    void wallForces(Scene& scene);
    void checkInitialOverlaps(Scene& scene) const;
    void refreshPairConstants(const Scene& scene);

    using Kernel = void (InteractionLoop::*)(Scene&);
    Kernel kernel_ = nullptr;
    std::string kernelName_;
    std::size_t nMat_ = 0;
    std::vector<HealPhys> unitPhys_;      // per material pair, for a12 = 1 (Ip2)
    std::vector<HealPhys> unitWallPhys_;  // per (wall, material), for a12 = 1
    // δ* and (k2-k1)/δ* of each candidate pair (they depend on its a12) and its image offset, valid for pair list
    // `pairVersion_`: spares the law two divisions per contact and step.
    std::vector<Real> pairDeltaStar_, pairSlope_;
    std::vector<Vector3r> pairShift_;  // periodic image offset shift ⊙ L of each pair
    std::uint64_t pairVersion_ = ~std::uint64_t(0);
    // Several threads (InteractionLoop.cpp, planBlocks): blocks of pairs by i, and the cross
    // pairs (j in a later block) computed first into records.
    struct PairResult {
        Vector3r f, qi, qj;  // force on i, torques on i and j
        bool touching;
    };
    void planBlocks(const Scene& scene, int threads);
    std::vector<std::int32_t> blockFirst_;   // first particle of each block (+ end)
    std::vector<std::int64_t> blockPair_;    // first pair of each block (+ end)
    std::vector<std::int32_t> cross_;        // pair index of each cross pair
    std::vector<std::int32_t> crossSlot_;    // per pair: its cross slot, or -1
    std::vector<std::int32_t> crossJStart_, crossJ_;  // per particle: cross slots where it is j
    std::vector<PairResult> crossOut_;
    std::uint64_t blockVersion_ = ~std::uint64_t(0);
    int blockThreads_ = 0;
    std::vector<Real> wallLoad_;  // per (wall, particle): f_n of that contact
};

}  // namespace healdem

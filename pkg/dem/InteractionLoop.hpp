// InteractionLoop: for every candidate pair of the collider and every particle-wall pair,
// Ig2 (geometry) -> Ip2 (constants) -> Law2 (force, history), and the forces summed onto the
// particles and walls. The kernel is a template over the scene's effect set (pkg/dem/Effects.hpp),
// chosen when a run starts: a scene pays only for the physics it has.
//
// Determinism: pair forces are summed per particle in increasing pair index, whatever the thread
// count (one thread scatters in pair order; several compute per-pair forces in parallel and
// gather them per particle in the same order), and wall loads are summed in particle order.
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
    // Per-pair results when several threads compute them, one record per pair so that the
    // gather reads one place.
    struct PairResult {
        Vector3r f, qi, qj;  // force on i, torques on i and j
        bool touching;
    };
    std::vector<PairResult> pairOut_;
    std::vector<Real> wallLoad_;  // per (wall, particle): f_n of that contact
};

}  // namespace healdem

// Collider: linked cells plus a Verlet list with a skin (YADE's verletDist). The list holds every
// pair closer than a_i + a_j + skin; it is rebuilt only when some particle has moved more than
// half the skin since the last build (then no pair can have come into contact unseen), or when
// the particle count changed. Contact history is carried across rebuilds by ContactStore::merge.
// Cost: linear in N for a build (counting sort into cells), linear for the displacement check.
#pragma once
#include <vector>

#include "../core/Engine.hpp"
#include "../core/Scene.hpp"

namespace healdem {

class Collider : public Engine {
public:
    Real skin = 0;         // [mm]; 0: 0.2 × the mean radius, set at the first start
    long rebuildEvery = 0; // also rebuild every k steps (0: only when needed); for tests

    std::string name() const override { return "Collider"; }
    bool shared() const override { return true; }
    void start(Scene& scene) override;
    void action(Scene& scene) override;
    void save(StateWriter& w) const override;
    void load(StateReader& r) override;

    long rebuilds() const { return rebuilds_; }
    void build(Scene& scene);  // rebuild now

private:
    Real moved2(const Scene& scene, std::size_t begin, std::size_t end) const;  // largest squared displacement
    bool needsRebuild(const Scene& scene) const;

    std::vector<Vector3r> refPos_;  // positions at the last build
    long rebuilds_ = 0;
    long sinceBuild_ = 0;           // steps since the last build (between runs)
    // What each thread knows during a run: its particles' largest displacement (two slots,
    // alternating by step, so that a thread a step ahead never overwrites what another still
    // reads) and its own count of steps since the last build; all threads decide alike.
    struct alignas(64) Lane {
        Real moved2[2];
        long since;
        int tick;
    };
    std::vector<Lane> lanes_;
};

}  // namespace healdem

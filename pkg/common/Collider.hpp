// Collider: linked cells plus a Verlet list with a skin (YADE's verletDist). The list holds every
// pair closer than a_i + a_j + skin; it is rebuilt only when some particle has moved more than
// half the skin since the last build (then no pair can have come into contact unseen), or when
// the particle count changed. Contact history is carried across rebuilds by ContactStore::mergeRange.
// Cost: linear in N for a build (counting sort into cells), linear for the displacement check.
//
// The displacement check, which reads every position every step, also watches the run: a
// non-finite position or a particle that moved more than half the skin in one step (|v| Δt >
// skin/2, about δ*: no contact is resolved at that speed) stops it at once (Scene::unstable),
// before the step's forces are computed from it; so does a centre on or beyond a wall, looked for
// on the walls' Verlet lists, which hold every particle that can reach a wall (buildNear). Non-finite
// forces and velocities reach the positions within the step they arise (leapfrog), so they are
// caught at the next step.
#pragma once
#include <array>
#include <vector>

#include "../core/Engine.hpp"
#include "../core/Fields.hpp"
#include "../core/Scene.hpp"

namespace healdem {

#define COLLIDER_FIELDS(F)                                                                                       \
    F(Real, skin, 0, "mm", valid::atLeast(0, " (0: 0.2 x the mean radius, set when a run starts)"), Param,        \
      "Verlet skin; a new skin acts from the next rebuild")                                                       \
    F(long, rebuildEvery, 0, "steps", valid::atLeast(0, " (0: rebuild only when needed)"), Param,                \
      "also rebuild every this many steps (for tests)")

class Collider : public Engine {
public:
    HEALDEM_FIELDS(Collider, COLLIDER_FIELDS)

    std::string name() const override { return "Collider"; }
    bool shared() const override { return true; }
    void start(Scene& scene) override;
    void action(Scene& scene) override;
    void recheck(Scene& scene) override;  // a skin set inside a run (0: auto again)
    void reorder(const std::vector<std::int32_t>& from) override;
    void teamChanged(Scene&) override {
        for (Lane& l : lanes_) l = lanes_[0];
    }
    void save(StateWriter& w) const override;
    void load(StateReader& r) override;

    void validate() const { checkFields(*this, "Collider."); }

    long rebuilds() const { return rebuilds_; }
    long reorders() const { return reorders_; }  // times the spatial order was made afresh
    void checkCell(const Scene& scene) const;  // the periodic cell holds one image per pair
    // Each wall's Verlet list (WallContacts::near): the particles whose centre at the last build
    // was less than a_i + skin from the wall as it stands now. It holds every particle that can
    // touch the wall while no particle has moved more than skin/2 since the build and the wall no
    // more than skin/2 since this list: the wall's load and contacts come from it alone. A centre
    // on or beyond a wall stops the run here (Scene::unstable).
    void buildNear(Scene& scene);

private:
    // What a thread's particles did: the largest squared displacement since the last build, the
    // sum of all of them (non-finite once any position is) and the largest squared speed (the
    // last step moved each particle by vel Δt), and whether one of them on a wall's Verlet list
    // has its centre on or beyond that wall.
    struct Watch {
        Real moved2 = 0, sum = 0, speed2 = 0;
        bool crossed = false;
    };
    Watch watch(const Scene& scene, std::size_t begin, std::size_t end) const;
    bool crossed(const Scene& scene, std::size_t begin, std::size_t end) const;
    bool needsRebuild(const Scene& scene) const;
    [[noreturn]] void reportUnstable(const Scene& scene) const;

    // A build in parts that the threads share, each its own particles (Scene::owned) or slots,
    // with serial steps between them (Collider.cpp, build): the same list for any thread count.
    struct Grid {
        bool periodic = false;
        Vector3r L, lo, extent, edge;  // edge: of a cell
        int nc[3] = {1, 1, 1};
        std::size_t nCells = 0;
        std::vector<std::int32_t> cellStart, cellList;
        // Per (thread, cell), [t * nCells + c]: the thread's particles in the cell, then the next
        // slot for them (a cell's slots hold its particles in index order: thread by thread).
        std::vector<std::int32_t> cellCount;
        // Per slot of cellList: the particle's position relative to lo, wrapped into the periodic
        // cell, its radius (these padded, Collider.cpp), its cell coordinates and its periodic
        // image (position = lo + wrapped + image L), so that a cell's candidates are read in a row.
        std::vector<Real> x, y, z, r;
        std::vector<std::array<std::int32_t, 3>> coords, image;
        // The binning's scratch, per particle (kept: no allocation per build).
        std::vector<std::int32_t> cellOf;
        std::vector<std::array<std::int32_t, 3>> coordsOf, imageOf;
        std::vector<Vector3r> wrappedOf;
        // Per axis and cell coordinate c, its neighbours (near[a][nearStart[a][c] ..
        // nearStart[a][c + 1])): the neighbour's coordinate times the axis' stride in the cell
        // index, and the wrap (-1, 0, 1) that takes it next to c. One entry per image: an axis of
        // one or two periodic cells lists a cell more than once, with different wraps.
        struct Near {
            std::int32_t offset, wrap, side;  // side: -1, 0, 1 (below, at, above c)
            Real by;                           // wrap L [mm]
        };
        std::vector<Near> near[3];
        std::vector<std::int32_t> nearStart[3];
        // Along x the neighbours are consecutive cells (x is numbered fastest): per x coordinate c
        // and the x neighbours a particle reaches, xRuns[4 c + reach] (reach bit 0: the cell below,
        // bit 1: the one above; the cell at c always), the runs of consecutive cells of one wrap,
        // each read as one slot range (one at most, two where a periodic row wraps).
        struct XRun {
            std::int32_t first, end, wrap;  // cells [first, end) of the row (x coordinates times 1)
            Real by;                        // wrap L [mm]
        };
        struct XRuns {
            XRun run[3];
            int count;
        };
        std::vector<XRuns> xRuns;
    };
    // A candidate kept: its slot and the visit (neighbour cell and wrap) it was found in.
    struct Candidate {
        std::int32_t slot, visit;
    };
    // What one thread found (a cache line apart from the next thread's: every pair found moves
    // the ends of these vectors).
    struct alignas(64) Found {
        std::vector<Pair> pairs;
        std::vector<ImageShift> shifts;
        std::vector<Candidate> scratch;  // one particle's candidates (kept: no allocation per build)
        std::int64_t nonFinite = -1, drifted = -1;  // a particle binning found unfit (reported serially)
        double seconds = -1;                         // its last search took (in a run; -1: not timed) [s]
    };
    void build(Scene& scene, bool inRun);
    void frame(Scene& scene);                                  // serial
    void binCount(Scene& scene, int t, std::size_t begin, std::size_t end);
    void binOffsets(Scene& scene);                             // serial
    void binPlace(const Scene& scene, int t, std::size_t begin, std::size_t end);
    void search(std::size_t begin, std::size_t end, Found& out, std::int32_t* countI) const;
    void balanceSearch();                                      // serial
    void sortOffsets(Scene& scene);                            // serial
    void place(int t, std::size_t n);
    void sortRange(Scene& scene, std::size_t begin, std::size_t end);
    void adopt(Scene& scene);                                  // serial
    Grid grid_;
    std::vector<Found> found_;      // per thread
    std::vector<Pair> fresh_;       // the assembled list (then the old one: its memory is reused)
    std::vector<ImageShift> freshShift_;
    // Per (thread, particle), [t * n + i]: the pairs of i that thread found, then the next place
    // for them in fresh_; and per particle the first place of its pairs (+ the end).
    std::vector<std::int32_t> countI_;
    std::vector<std::int32_t> firstOf_;
    std::vector<std::size_t> searchShare_;  // per thread: the slots it searches [share[t], share[t + 1])
    std::vector<double> searchSpeed_;       // balanceSearch()'s scratch

    // The spatial order a run keeps the particles in (doc/threads.md "Spatial order"): the user's
    // index of the particle at each place. Kept across runs and in state files, so that a run in
    // parts sums in the order of one whole run; made afresh when a run starts with another particle
    // count or a decayed order placed by hand, and inside a run at every kOrderEvery-th step of
    // the scene (Collider.cpp) where it has decayed: moments that depend on neither the rebuilds
    // nor the thread count.
    Reorder order_;
    long reorders_ = 0;
    Real aMax_ = 0;  // the largest radius (set at start: radii are fixed while a run lasts) [mm]
    void renewOrder(Scene& scene);

    std::vector<Vector3r> refPos_;  // positions at the last build
    Real builtSkin_ = 0;            // the skin of the last build (a new skin acts from the next one)
    std::vector<Real> nearWall_;    // each wall's position when its near list was made [mm]
    long rebuilds_ = 0;
    long sinceBuild_ = 0;           // steps since the last build (between runs)
    // What each thread knows during a run: its particles' largest displacement (two slots,
    // alternating by step, so that a thread a step ahead never overwrites what another still
    // reads) and its own count of steps since the last build; all threads decide alike.
    struct alignas(64) Lane {
        Watch seen[2];
        long since;
        long step;  // the scene's step (Scene::step is updated on thread 0 only)
        int tick;
    };
    std::vector<Lane> lanes_;
};

}  // namespace healdem

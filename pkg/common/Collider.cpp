#include "Collider.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "../core/FieldState.hpp"
#include "../core/Validate.hpp"

namespace healdem {

namespace {
// Image shifts are held in 32 bits: a pair may be at most this many cells apart.
constexpr Real kMaxShift = Real(1 << 30);
// The spatial order is checked every kOrderEvery steps of the scene and made afresh when more
// than kDisorder of the neighbours in storage are out of order (doc/performance.md).
constexpr long kOrderEvery = 1000;
constexpr double kDisorder = 0.25;

bool isPermutation(const Reorder& order, std::size_t n) {
    if (order.size() != n) return false;
    std::vector<char> seen(n, 0);
    for (std::int32_t u : order) {
        if (u < 0 || static_cast<std::size_t>(u) >= n || seen[u]) return false;
        seen[u] = 1;
    }
    return true;
}
}  // namespace

void Collider::start(Scene& scene) {
    // The particles are in the user's order here: put them in the spatial order for the run.
    const Particles& p = scene.particles;
    aMax_ = *std::max_element(p.radius.begin(), p.radius.end());
    bool fresh = !isPermutation(order_, p.size());
    if (!fresh && scene.placedByHand()) {
        std::vector<Vector3r> x(p.size());
        for (std::size_t r = 0; r < x.size(); ++r) x[r] = p.pos[order_[r]];
        fresh = disorder(x, aMax_, scene.cell) > kDisorder;
    }
    if (fresh) {
        order_ = spatialOrder(p.pos, aMax_, scene.cell);
        ++reorders_;
    }
    scene.reorder(order_);
    if (skin == 0) skin = 0.2 * orderFreeSum(p.radius) / static_cast<Real>(p.size());
    validate();
    checkCell(scene);
    if (!lanes_.empty()) sinceBuild_ = lanes_[0].since;  // counted by the last run
    if (needsRebuild(scene)) {
        build(scene);
    } else {
        buildNear(scene);  // walls may have been set or moved since (and state files do not keep it)
    }
    lanes_.assign(scene.threads, Lane{{Watch(), Watch()}, sinceBuild_, scene.step, 0});
    found_.resize(scene.threads);
}

void Collider::checkCell(const Scene& scene) const {
    if (!scene.cell.enabled) return;
    const Particles& p = scene.particles;
    const Real aMax = *std::max_element(p.radius.begin(), p.radius.end());
    for (int a = 0; a < 3; ++a) {
        const Real need = 2 * (2 * aMax + skin);
        if (scene.cell.size[a] < need) {
            std::ostringstream s;
            s.precision(6);
            s << "periodic cell size[" << "xyz"[a] << "] = " << scene.cell.size[a]
              << " mm is too small: must be >= 2 (2 a_max + skin) = " << need
              << " mm so that each pair has one nearest image (skin = " << skin << " mm)";
            throw std::invalid_argument(s.str());
        }
    }
}

void Collider::recheck(Scene& scene) {
    // (A wall moved by hand needs nothing here: action() refreshes the walls' lists when a wall
    // has moved skin/2, whoever moved it.)
    if (skin == builtSkin_) return;
    if (skin == 0) {
        skin = builtSkin_;  // auto: the skin the first start chose
        return;
    }
    checkCell(scene);  // acts from the next build
}

void Collider::reorder(const std::vector<std::int32_t>& from) { permute(refPos_, from); }

void Collider::renewOrder(Scene& scene) {
    const Particles& p = scene.particles;
    if (disorder(p.pos, aMax_, scene.cell) <= kDisorder) return;
    const Reorder from = spatialOrder(p.pos, aMax_, scene.cell);
    for (std::size_t r = 0; r < from.size(); ++r) order_[r] = static_cast<std::int32_t>(scene.userIndex(from[r]));
    scene.reorder(from);
    ++reorders_;
}

void Collider::action(Scene& scene) {
    Lane& me = lanes_[scene.rank()];
    if (++me.step % kOrderEvery == 0 && !scene.serial([&] { renewOrder(scene); })) return;
    ++me.since;
    me.tick ^= 1;
    const Scene::Range r = scene.owned();
    me.seen[me.tick] = watch(scene, r.begin, r.end);
    scene.barrier();
    Watch all;
    for (int t = 0; t < scene.team(); ++t) {
        const Watch& w = lanes_[t].seen[me.tick];
        all.moved2 = std::max(all.moved2, w.moved2);
        all.speed2 = std::max(all.speed2, w.speed2);
        all.sum += w.sum;
    }
    const Real halfSkin2 = builtSkin_ * builtSkin_ / 4;
    const bool stale = all.moved2 > halfSkin2;
    // Unstable: a non-finite position, or a particle that moved more than half the skin in the
    // last step (|v| Δt > skin/2).
    if (!std::isfinite(all.sum) || all.speed2 * scene.dt * scene.dt > halfSkin2) {
        scene.serial([&] { reportUnstable(scene); });
        return;
    }
    if (stale || (rebuildEvery > 0 && me.since >= rebuildEvery)) {
        // In parallel: the cells on one thread, each thread the pairs of its particles, the
        // list assembled on one thread (in particle order, whatever the thread count).
        if (!scene.serial([&] { bin(scene); })) return;
        search(scene, r.begin, r.end, found_[scene.rank()]);
        scene.serial([&] { finish(scene); });
        return;
    }
    for (std::size_t w = 0; w < scene.walls.size(); ++w)
        if (std::abs(scene.walls[w].position - nearWall_[w]) > builtSkin_ / 2) {
            scene.serial([&] { buildNear(scene); });
            return;
        }
}

void Collider::buildNear(Scene& scene) {
    const Particles& p = scene.particles;
    nearWall_.resize(scene.walls.size());
    for (std::size_t w = 0; w < scene.walls.size(); ++w) {
        const Wall& wall = scene.walls[w];
        WallContacts& wc = scene.wallContacts[w];
        wc.near.clear();
        for (std::size_t i = 0; i < p.size(); ++i)
            if ((refPos_[i][wall.axis] - wall.position) * wall.inwardSign() - p.radius[i] < builtSkin_)
                wc.near.push_back(static_cast<std::int32_t>(i));
        wc.nearLoad.assign(wc.near.size(), 0);
        nearWall_[w] = wall.position;
    }
}

Collider::Watch Collider::watch(const Scene& scene, std::size_t begin, std::size_t end) const {
    const Vector3r* pos = scene.particles.pos.data();
    const Vector3r* vel = scene.particles.vel.data();
    const Vector3r* ref = refPos_.data();
    Watch w;
    for (std::size_t i = begin; i < end; ++i) {
        const Real d2 = (pos[i] - ref[i]).squaredNorm();
        w.moved2 = std::max(w.moved2, d2);
        w.speed2 = std::max(w.speed2, vel[i].squaredNorm());
        w.sum += d2;
    }
    return w;
}

void Collider::reportUnstable(const Scene& scene) const {
    const Particles& p = scene.particles;
    std::size_t i;
    std::string what;
    if (scene.findUnstable(i, what)) scene.unstable(i, what);
    std::size_t fast = 0;
    for (std::size_t k = 1; k < p.size(); ++k)
        if (p.vel[k].squaredNorm() > p.vel[fast].squaredNorm()) fast = k;
    scene.unstable(fast, "moved " + withUnit(p.vel[fast].norm() * scene.dt, "mm") +
                             " in one step, more than half the Verlet skin (" + withUnit(builtSkin_ / 2, "mm") +
                             ", about the plastic overlap delta*): no contact is resolved at that speed (if it is "
                             "meant, enlarge Collider.skin)");
}

bool Collider::needsRebuild(const Scene& scene) const {
    const std::size_t n = scene.particles.size();
    if (refPos_.size() != n) return true;
    if (rebuildEvery > 0 && sinceBuild_ >= rebuildEvery) return true;
    return watch(scene, 0, n).moved2 > builtSkin_ * builtSkin_ / 4 || skin != builtSkin_;
}

void Collider::build(Scene& scene) {
    bin(scene);
    found_.resize(1);
    search(scene, 0, scene.particles.size(), found_[0]);
    finish(scene);
}

void Collider::bin(Scene& scene) {
    const Particles& p = scene.particles;
    const std::size_t n = p.size();
    for (std::size_t i = 0; i < n; ++i)  // a cell index of a non-finite position is undefined
        if (!isFinite(p.pos[i])) scene.unstable(i, "has a non-finite position");
    Grid& g = grid_;
    g.periodic = scene.cell.enabled;
    g.L = scene.cell.size;
    const Real aMax = *std::max_element(p.radius.begin(), p.radius.end());
    Real h = 2 * aMax + skin;  // cell edge >= the longest listed distance
    // Cell grid over the periodic cell, or over the particles' bounding box.
    if (g.periodic) {
        g.lo.setZero();
        g.extent = g.L;
    } else {
        g.lo = p.pos[0];
        Vector3r hi = p.pos[0];
        for (const Vector3r& x : p.pos) {
            g.lo = g.lo.cwiseMin(x);
            hi = hi.cwiseMax(x);
        }
        g.extent = (hi - g.lo).cwiseMax(Vector3r::Constant(h));
        // Keep the cell count near N at most (sparse scenes would otherwise waste memory).
        while ((g.extent / h).array().floor().prod() > 8.0 * static_cast<Real>(n) + 27) h *= 1.5;
    }
    for (int a = 0; a < 3; ++a) g.nc[a] = std::max(1, static_cast<int>(std::floor(g.extent[a] / h)));
    const std::size_t nCells = static_cast<std::size_t>(g.nc[0]) * g.nc[1] * g.nc[2];
    std::vector<std::int32_t> cellOf(n);
    g.cellStart.assign(nCells + 1, 0);
    g.cellList.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        cellOf[i] = g.cellOf(p.pos[i]);
        ++g.cellStart[cellOf[i] + 1];
    }
    for (std::size_t c = 0; c < nCells; ++c) g.cellStart[c + 1] += g.cellStart[c];
    std::vector<std::int32_t> fill(g.cellStart.begin(), g.cellStart.end() - 1);
    for (std::size_t i = 0; i < n; ++i) g.cellList[fill[cellOf[i]]++] = static_cast<std::int32_t>(i);
    // Neighbour offsets per axis, without duplicates when an axis has fewer than 3 cells.
    for (int a = 0; a < 3; ++a) {
        g.offsets[a].clear();
        for (int d = -1; d <= 1; ++d) {
            if (!g.periodic && g.nc[a] == 1 && d != 0) continue;
            const int o = g.periodic ? ((d % g.nc[a]) + g.nc[a]) % g.nc[a] : d;
            if (g.periodic && std::find(g.offsets[a].begin(), g.offsets[a].end(), o) != g.offsets[a].end()) continue;
            g.offsets[a].push_back(o);
        }
    }
}

int Collider::Grid::coord(const Vector3r& x, int a) const {
    Real u = x[a] - lo[a];
    if (periodic) u -= L[a] * std::floor(u / L[a]);
    const int c = static_cast<int>(u / extent[a] * nc[a]);
    return std::min(std::max(c, 0), nc[a] - 1);
}

void Collider::search(const Scene& scene, std::size_t begin, std::size_t end, Found& out) const {
    // The candidate pairs (i, j > i) of i in [begin, end), sorted by (i, j); it throws nothing (it
    // runs on every thread): a drift beyond the 32-bit shifts is kept for finish() to report.
    // The run keeps the particles in spatial order and each cell's list ascends, so the j <= i
    // of a neighbour cell are skipped without a look at their positions, whole cells at once
    // where all its particles come before i. Coordinates are held in scalars: a 3-vector built
    // component by component on the stack would stall on store forwarding at every candidate.
    const Vector3r* pos = scene.particles.pos.data();
    const Real* radius = scene.particles.radius.data();
    const std::int32_t* list = grid_.cellList.data();
    const Grid& g = grid_;
    const Real invL[3] = {1 / g.L[0], 1 / g.L[1], 1 / g.L[2]};
    out.pairs.clear();
    out.shifts.clear();
    out.drifted = -1;
    std::vector<Candidate>& mine = out.scratch;
    for (std::size_t i = begin; i < end; ++i) {
        const std::int32_t me = static_cast<std::int32_t>(i);
        const Real x[3] = {pos[i][0], pos[i][1], pos[i][2]};
        const int c[3] = {g.coord(pos[i], 0), g.coord(pos[i], 1), g.coord(pos[i], 2)};
        mine.clear();
        for (int ox : g.offsets[0]) {
            const int cx = g.periodic ? (c[0] + ox) % g.nc[0] : c[0] + ox;
            if (cx < 0 || cx >= g.nc[0]) continue;
            for (int oy : g.offsets[1]) {
                const int cy = g.periodic ? (c[1] + oy) % g.nc[1] : c[1] + oy;
                if (cy < 0 || cy >= g.nc[1]) continue;
                for (int oz : g.offsets[2]) {
                    const int cz = g.periodic ? (c[2] + oz) % g.nc[2] : c[2] + oz;
                    if (cz < 0 || cz >= g.nc[2]) continue;
                    const int cell = (cx * g.nc[1] + cy) * g.nc[2] + cz;
                    std::int32_t k = g.cellStart[cell];
                    const std::int32_t last = g.cellStart[cell + 1];
                    if (k == last || list[last - 1] <= me) continue;
                    while (list[k] <= me) ++k;
                    for (; k < last; ++k) {
                        const std::int32_t j = list[k];
                        Real d[3] = {x[0] - pos[j][0], x[1] - pos[j][1], x[2] - pos[j][2]};
                        Candidate cand{{me, j}, {{0, 0, 0}}};
                        if (g.periodic) {
                            for (int a = 0; a < 3; ++a) {
                                // nearbyint: one instruction, where round calls libm; times 1/L
                                // instead of over L: either differs only at exactly half a cell,
                                // beyond reach.
                                const Real sh = -std::nearbyint(d[a] * invL[a]);
                                if (!(std::abs(sh) < kMaxShift)) {
                                    if (out.drifted < 0) out.drifted = static_cast<std::int64_t>(i);
                                    continue;
                                }
                                cand.shift.s[a] = static_cast<std::int32_t>(sh);
                                d[a] += sh * g.L[a];
                            }
                        }
                        const Real reach = radius[i] + radius[j] + skin;
                        if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < reach * reach) mine.push_back(cand);
                    }
                }
            }
        }
        std::sort(mine.begin(), mine.end(), [](const Candidate& a, const Candidate& b) { return a.pair.j < b.pair.j; });
        for (const Candidate& m : mine) {
            out.pairs.push_back(m.pair);
            out.shifts.push_back(m.shift);
        }
    }
}

void Collider::finish(Scene& scene) {
    // The threads' pairs in thread order: their particle ranges ascend, so the list is sorted.
    std::vector<Pair> fresh;
    std::vector<ImageShift> freshShift;
    // (Only the threads that stepped: the others' lists are from an earlier build, Crowding.hpp.)
    const auto mine = found_.begin() + scene.team();
    std::size_t total = 0;
    for (auto f = found_.begin(); f != mine; ++f) {
        if (f->drifted >= 0)
            scene.unstable(static_cast<std::size_t>(f->drifted), "has drifted more than 2^30 periodic cells from a "
                                                                  "neighbour (image shifts are 32-bit)");
        total += f->pairs.size();
    }
    fresh.reserve(total);
    freshShift.reserve(total);
    for (auto f = found_.begin(); f != mine; ++f) {
        fresh.insert(fresh.end(), f->pairs.begin(), f->pairs.end());
        freshShift.insert(freshShift.end(), f->shifts.begin(), f->shifts.end());
    }
    scene.contacts.merge(std::move(fresh), std::move(freshShift));
    refPos_ = scene.particles.pos;
    builtSkin_ = skin;
    buildNear(scene);
    sinceBuild_ = 0;
    for (Lane& l : lanes_) l.since = 0;
    ++rebuilds_;
}

void Collider::save(StateWriter& w) const {
    saveFields(w, "collider", *this);
    w.vectors("collider.reference_positions", refPos_);
    w.integer("collider.rebuilds", rebuilds_);
    w.integer("collider.since_build", lanes_.empty() ? sinceBuild_ : lanes_[0].since);
    w.integers("collider.order", std::vector<std::int64_t>(order_.begin(), order_.end()));
}
void Collider::load(StateReader& r) {
    loadFields(r, "collider", *this);
    refPos_ = r.vectors("collider.reference_positions");
    rebuilds_ = r.integer("collider.rebuilds");
    sinceBuild_ = r.integer("collider.since_build");
    order_.clear();  // optional (older files): start() makes one; checked there
    if (r.next("collider.order")) {
        const std::vector<std::int64_t> order = r.integers("collider.order");
        order_.assign(order.begin(), order.end());
    }
    builtSkin_ = skin;  // the skin of the saved list (a skin set after its build acts from the next)
    lanes_.clear();
}

}  // namespace healdem

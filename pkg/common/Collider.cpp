#include "Collider.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "../core/FieldState.hpp"
#include "../core/Validate.hpp"

namespace healdem {

namespace {
// Image shifts are held in 32 bits: a particle may be at most this many periodic cells from the
// origin, two particles twice as many apart (Scene validation refuses more at a run's start).
constexpr Real kMaxImage = Real(1 << 29);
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
    g.aMax = *std::max_element(p.radius.begin(), p.radius.end());
    Real h = 2 * g.aMax + skin;  // cell edge >= the longest listed distance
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
    for (int a = 0; a < 3; ++a) {
        g.nc[a] = std::max(1, static_cast<int>(std::floor(g.extent[a] / h)));
        g.edge[a] = g.extent[a] / g.nc[a];
    }
    // Cells numbered x fastest, as the spatial order numbers its own (SpatialOrder.cpp): a cell's
    // neighbours above it in the index then mostly hold particles after its own.
    const int stride[3] = {1, g.nc[0], g.nc[0] * g.nc[1]};
    const std::size_t nCells = static_cast<std::size_t>(g.nc[0]) * g.nc[1] * g.nc[2];
    // A position relative to lo, wrapped into the periodic cell: u - L floor(u / L).
    const auto wrapped = [&](std::size_t i, int a) {
        const Real u = p.pos[i][a] - g.lo[a];
        return g.periodic ? u - g.L[a] * static_cast<Real>(g.image[i][a]) : u;
    };
    g.coords.resize(n);
    g.image.resize(g.periodic ? n : 0);
    std::vector<std::int32_t>& cellOf = g.cellOf;
    cellOf.resize(n);
    g.cellStart.assign(nCells + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
        std::int32_t c = 0;
        for (int a = 0; a < 3; ++a) {
            if (g.periodic) {
                const Real m = std::floor((p.pos[i][a] - g.lo[a]) / g.L[a]);
                if (!(std::abs(m) < kMaxImage))
                    scene.unstable(i, "has drifted more than 2^29 periodic cells from the origin (image shifts are "
                                      "32-bit)");
                g.image[i][a] = static_cast<std::int32_t>(m);
            }
            g.coords[i][a] = g.coord(wrapped(i, a), a);
            c += g.coords[i][a] * stride[a];
        }
        cellOf[i] = c;
        ++g.cellStart[c + 1];
    }
    for (std::size_t c = 0; c < nCells; ++c) g.cellStart[c + 1] += g.cellStart[c];
    g.next.assign(g.cellStart.begin(), g.cellStart.end() - 1);
    g.cellList.resize(n);
    g.slot.resize(n);
    g.x.resize(n);
    g.y.resize(n);
    g.z.resize(n);
    g.r.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        const std::int32_t k = g.next[cellOf[i]]++;
        g.cellList[k] = static_cast<std::int32_t>(i);
        g.slot[i] = k;
        g.x[k] = wrapped(i, 0);
        g.y[k] = wrapped(i, 1);
        g.z[k] = wrapped(i, 2);
        g.r[k] = p.radius[i];
    }
    // Neighbour coordinates per axis: c - 1, c, c + 1, wrapped where periodic.
    for (int a = 0; a < 3; ++a) {
        g.near[a].clear();
        g.nearStart[a].assign(1, 0);
        for (int c = 0; c < g.nc[a]; ++c) {
            for (int d = -1; d <= 1; ++d) {
                int o = c + d, wrap = 0;
                if (g.periodic && o < 0) {
                    o += g.nc[a];
                    wrap = -1;
                } else if (g.periodic && o >= g.nc[a]) {
                    o -= g.nc[a];
                    wrap = 1;
                } else if (o < 0 || o >= g.nc[a]) {
                    continue;
                }
                g.near[a].push_back({o * stride[a], wrap, d, wrap * (g.periodic ? g.L[a] : 0)});
            }
            g.nearStart[a].push_back(static_cast<std::int32_t>(g.near[a].size()));
        }
    }
}

int Collider::Grid::coord(Real u, int a) const {
    const int c = static_cast<int>(u / extent[a] * nc[a]);
    return std::min(std::max(c, 0), nc[a] - 1);
}

void Collider::search(const Scene& scene, std::size_t begin, std::size_t end, Found& out) const {
    // The candidate pairs (i, j > i) of i in [begin, end), sorted by (i, j); it throws nothing (it
    // runs on every thread). Each neighbour cell is visited with the wrap that puts it next to
    // i's cell, so a pair's image comes from the cell, not from a rounding per candidate. The run
    // keeps the particles in spatial order and each cell's list ascends, so the j <= i of a
    // neighbour cell are skipped without a look at their positions, whole cells at once where
    // all its particles come before i; the others are read in a row from the slot arrays and
    // kept without a branch (the test is true for about one candidate in fifteen).
    const Grid& g = grid_;
    const std::int32_t* list = g.cellList.data();
    const Real* xs = g.x.data();
    const Real* ys = g.y.data();
    const Real* zs = g.z.data();
    const Real* rs = g.r.data();
    out.pairs.clear();
    out.shifts.clear();
    std::vector<Candidate>& mine = out.scratch;
    for (std::size_t i = begin; i < end; ++i) {
        const std::int32_t me = static_cast<std::int32_t>(i);
        const std::int32_t at = g.slot[i];
        const Real reachI = rs[at] + skin;
        const std::array<std::int32_t, 3>& c = g.coords[i];
        // A neighbour cell farther from i than i's longest reach, r_i + a_max + skin, is
        // skipped: about half of the 27 for the bench packing. (A rounding that shortens a gap
        // keeps a cell; none that would lengthen it matters: it would drop a pair at exactly its
        // reach, which comes no nearer than touching before the next rebuild.)
        const Real reachMax = reachI + g.aMax;
        const Real farthest2 = reachMax * reachMax;
        struct Axis {
            const Grid::Near *begin, *end;
            Real gap2[3];  // the squared distance to the cell below, at, above
        };
        const auto axis = [&](int a, Real u) {
            const Grid::Near* n = g.near[a].data();
            const Real below = std::max(Real(0), u - c[a] * g.edge[a]);
            const Real above = std::max(Real(0), (c[a] + 1) * g.edge[a] - u);
            return Axis{n + g.nearStart[a][c[a]], n + g.nearStart[a][c[a] + 1], {below * below, 0, above * above}};
        };
        const Axis az = axis(2, zs[at]), ay = axis(1, ys[at]), ax = axis(0, xs[at]);
        std::size_t kept = 0;
        for (const Grid::Near* ez = az.begin; ez != az.end; ++ez) {
            const Real gz2 = az.gap2[ez->side + 1];
            if (gz2 >= farthest2) continue;
            const Real zi = zs[at] - ez->by;  // i seen from the neighbour's image
            for (const Grid::Near* ey = ay.begin; ey != ay.end; ++ey) {
                const Real gy2 = gz2 + ay.gap2[ey->side + 1];
                if (gy2 >= farthest2) continue;
                const Real yi = ys[at] - ey->by;
                for (const Grid::Near* ex = ax.begin; ex != ax.end; ++ex) {
                    if (gy2 + ax.gap2[ex->side + 1] >= farthest2) continue;
                    const Real xi = xs[at] - ex->by;
                    const std::int32_t cell = ez->offset + ey->offset + ex->offset;
                    std::int32_t k = g.cellStart[cell];
                    const std::int32_t last = g.cellStart[cell + 1];
                    if (k == last || list[last - 1] <= me) continue;
                    while (list[k] <= me) ++k;
                    if (mine.size() < kept + static_cast<std::size_t>(last - k)) mine.resize(2 * (kept + last - k));
                    for (; k < last; ++k) {
                        const Real dx = xi - xs[k], dy = yi - ys[k], dz = zi - zs[k];
                        const Real reach = reachI + rs[k];
                        mine[kept] = Candidate{k, {ex->wrap, ey->wrap, ez->wrap}};
                        kept += dx * dx + dy * dy + dz * dz < reach * reach;
                    }
                }
            }
        }
        std::sort(mine.begin(), mine.begin() + static_cast<std::ptrdiff_t>(kept),
                  [&](const Candidate& a, const Candidate& b) { return list[a.slot] < list[b.slot]; });
        for (std::size_t m = 0; m < kept; ++m) {
            const std::int32_t j = list[mine[m].slot];
            out.pairs.push_back({me, j});
            // x_i - x_j + s L is i minus j's neighbouring image: s = image_j - image_i - wrap.
            ImageShift s{{0, 0, 0}};
            if (g.periodic)
                for (int a = 0; a < 3; ++a) s.s[a] = g.image[j][a] - g.image[i][a] - mine[m].wrap[a];
            out.shifts.push_back(s);
        }
    }
}

void Collider::finish(Scene& scene) {
    // The threads' pairs in thread order: their particle ranges ascend, so the list is sorted.
    // (Only the threads that stepped: the others' lists are from an earlier build, Crowding.hpp.)
    const auto mine = found_.begin() + scene.team();
    std::size_t total = 0;
    for (auto f = found_.begin(); f != mine; ++f) total += f->pairs.size();
    fresh_.clear();
    freshShift_.clear();
    fresh_.reserve(total);
    freshShift_.reserve(total);
    for (auto f = found_.begin(); f != mine; ++f) {
        fresh_.insert(fresh_.end(), f->pairs.begin(), f->pairs.end());
        freshShift_.insert(freshShift_.end(), f->shifts.begin(), f->shifts.end());
    }
    scene.contacts.merge(fresh_, freshShift_);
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

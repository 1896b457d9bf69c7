#include "Collider.hpp"

#include <algorithm>
#include <cmath>
#if defined(__AVX2__)
#include <immintrin.h>
#endif
#include <limits>
#include <omp.h>
#include <sstream>
#include <stdexcept>

#include "../core/FieldState.hpp"
#include "../core/Validate.hpp"

namespace healdem {

namespace {
// Image shifts are held in 32 bits: a particle may be at most this many periodic cells from the
// origin, two particles twice as many apart (Scene validation refuses more at a run's start).
constexpr Real kMaxImage = Real(1 << 29);
// The pair search reads a cell's slots in chunks of this many (Collider::search).
constexpr int kChunk = 8;

// Bit u set: slot u of the chunk at x, y, z, r is within reach of (xi, yi, zi), |d|² < (ri +
// skin + r)², summed as (dx² + dy²) + dz² on either path (the same list with and without AVX2).
unsigned chunkHits(const Real* x, const Real* y, const Real* z, const Real* r, Real xi, Real yi, Real zi,
                   Real reachI) {
    unsigned hit = 0;
#if defined(__AVX2__)
    const __m256d px = _mm256_set1_pd(xi), py = _mm256_set1_pd(yi), pz = _mm256_set1_pd(zi);
    const __m256d pr = _mm256_set1_pd(reachI);
    for (int u = 0; u < kChunk; u += 4) {
        const __m256d dx = _mm256_sub_pd(px, _mm256_loadu_pd(x + u));
        const __m256d dy = _mm256_sub_pd(py, _mm256_loadu_pd(y + u));
        const __m256d dz = _mm256_sub_pd(pz, _mm256_loadu_pd(z + u));
        const __m256d d2 =
            _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
        const __m256d reach = _mm256_add_pd(pr, _mm256_loadu_pd(r + u));
        hit |= static_cast<unsigned>(_mm256_movemask_pd(_mm256_cmp_pd(d2, _mm256_mul_pd(reach, reach), _CMP_LT_OQ)))
               << u;
    }
#else
    for (int u = 0; u < kChunk; ++u) {
        const Real dx = xi - x[u], dy = yi - y[u], dz = zi - z[u];
        const Real reach = reachI + r[u];
        hit |= static_cast<unsigned>(dx * dx + dy * dy + dz * dz < reach * reach) << u;
    }
#endif
    return hit;
}
// The spatial order is checked every kOrderEvery steps of the scene and made afresh when more
// than kDisorder of the neighbours in storage are out of order (doc/performance.md).
constexpr long kOrderEvery = 1000;
constexpr double kDisorder = 0.25;

// Counts per (thread, bucket), count[t * buckets + b], turned in place into each thread's first
// place in the bucket: buckets in order, a bucket's places thread by thread (so the threads'
// items come in index order whatever the team). first[b]: the bucket's first place; first[buckets]
// the total.
void placesByThread(std::vector<std::int32_t>& count, std::size_t buckets, std::size_t team, std::int32_t* first) {
    std::int32_t next = 0;
    for (std::size_t b = 0; b < buckets; ++b) {
        first[b] = next;
        for (std::size_t t = 0; t < team; ++t) {
            const std::int32_t k = count[t * buckets + b];
            count[t * buckets + b] = next;
            next += k;
        }
    }
    first[buckets] = next;
}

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
        build(scene, false);
    } else {
        buildNear(scene);  // walls may have been set or moved since (and state files do not keep it)
    }
    lanes_.assign(scene.threads, Lane{{Watch(), Watch()}, sinceBuild_, scene.step, 0});
    found_.resize(scene.threads);
}

void Collider::checkCell(const Scene& scene) const {
    if (!scene.cell.enabled) return;
    for (int a = 0; a < 3; ++a) {
        const Real need = 2 * (2 * aMax_ + skin);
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
    Watch& mine = me.seen[me.tick];
    mine = watch(scene, r.begin, r.end);
    mine.crossed = crossed(scene, r.begin, r.end);
    scene.barrier();
    Watch all;
    for (int t = 0; t < scene.team(); ++t) {
        const Watch& w = lanes_[t].seen[me.tick];
        all.moved2 = std::max(all.moved2, w.moved2);
        all.speed2 = std::max(all.speed2, w.speed2);
        all.sum += w.sum;
        all.crossed |= w.crossed;
    }
    const Real halfSkin2 = builtSkin_ * builtSkin_ / 4;
    const bool stale = all.moved2 > halfSkin2;
    // Unstable: a non-finite position, a particle that moved more than half the skin in the last
    // step (|v| Δt > skin/2), or a centre on or beyond a wall. The walls' Verlet lists hold every
    // particle that can have reached a wall unless this check rebuilds them: buildNear then looks
    // again.
    if (!std::isfinite(all.sum) || all.speed2 * scene.dt * scene.dt > halfSkin2 || all.crossed) {
        scene.serial([&] { reportUnstable(scene); });
        return;
    }
    if (stale || (rebuildEvery > 0 && me.since >= rebuildEvery)) {
        build(scene, true);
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
        wc.nearContact.assign(wc.near.size(), 0);
        nearWall_[w] = wall.position;
    }
    if (crossed(scene, 0, p.size())) reportUnstable(scene);
}

bool Collider::crossed(const Scene& scene, std::size_t begin, std::size_t end) const {
    // Thread-owned parts of the walls' Verlet lists (ascending): [begin, end) of each.
    const Vector3r* pos = scene.particles.pos.data();
    for (std::size_t w = 0; w < scene.walls.size(); ++w) {
        const Wall& wall = scene.walls[w];
        const WallContacts& wc = scene.wallContacts[w];
        std::size_t first, last;
        wc.nearPart(begin, end, first, last);
        const int axis = wall.axis;
        const Real at = wall.position, sign = wall.inwardSign();
        for (std::size_t k = first; k < last; ++k)
            if (!((pos[wc.near[k]][axis] - at) * sign > 0)) return true;
    }
    return false;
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

void Collider::build(Scene& scene, bool inRun) {
    // Every thread its own particles (Scene::owned) and the slots of the same bounds, which in the
    // run's spatial order hold about the same particles, so that each thread mostly reads what it
    // wrote; one thread for the few serial steps between. Outside a run (start) all on this thread.
    const auto serial = [&](auto&& fn) {
        if (inRun) return scene.serial(fn);
        fn();
        return true;
    };
    const auto meet = [&] {
        if (inRun) scene.barrier();
    };
    const int t = scene.rank();
    const Scene::Range r = scene.owned();
    const std::size_t n = scene.particles.size();
    if (!serial([&] { frame(scene); })) return;
    binCount(scene, t, r.begin, r.end);
    if (!serial([&] { binOffsets(scene); })) return;
    binPlace(scene, t, r.begin, r.end);
    meet();
    // The search by shares of the slots that follow its own measured times (balanceSearch).
    const double started = inRun ? omp_get_wtime() : 0;
    search(searchShare_[t], searchShare_[t + 1], found_[t], countI_.data() + t * n);
    if (inRun) found_[t].seconds = omp_get_wtime() - started;
    if (!serial([&] { sortOffsets(scene); })) return;
    place(t, n);
    meet();
    sortRange(scene, r.begin, r.end);
    serial([&] { adopt(scene); });
}

void Collider::frame(Scene& scene) {
    // The grid, its neighbour tables and the build's arrays sized for this particle count and team.
    const Particles& p = scene.particles;
    const std::size_t n = p.size();
    const std::size_t team = static_cast<std::size_t>(scene.team());
    Grid& g = grid_;
    g.periodic = scene.cell.enabled;
    g.L = scene.cell.size;
    Real h = 2 * aMax_ + skin;  // cell edge >= the longest listed distance (radii are fixed in a run)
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
    g.nCells = static_cast<std::size_t>(g.nc[0]) * g.nc[1] * g.nc[2];
    // Cells numbered x fastest, as the spatial order numbers its own (SpatialOrder.cpp): the slots
    // then come in about the particles' order, and a thread's share of them (its particle range's
    // bounds) holds about its own particles.
    const int stride[3] = {1, g.nc[0], g.nc[0] * g.nc[1]};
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
    g.xRuns.resize(4 * static_cast<std::size_t>(g.nc[0]));
    for (int c = 0; c < g.nc[0]; ++c)
        for (int reach = 0; reach < 4; ++reach) {
            Grid::XRuns& runs = g.xRuns[4 * c + reach];
            runs.count = 0;
            for (std::int32_t k = g.nearStart[0][c]; k < g.nearStart[0][c + 1]; ++k) {
                const Grid::Near& e = g.near[0][k];
                if ((e.side < 0 && !(reach & 1)) || (e.side > 0 && !(reach & 2))) continue;
                Grid::XRun* last = runs.count > 0 ? &runs.run[runs.count - 1] : nullptr;
                if (last && last->end == e.offset && last->wrap == e.wrap) {
                    ++last->end;
                } else {
                    runs.run[runs.count++] = {e.offset, e.offset + 1, e.wrap, e.by};
                }
            }
        }
    g.cellCount.assign(team * g.nCells, 0);
    g.cellStart.resize(g.nCells + 1);
    g.imageOf.resize(n);
    g.coordsOf.resize(n);
    g.wrappedOf.resize(n);
    g.cellOf.resize(n);
    g.cellList.resize(n);
    g.coords.resize(n);
    g.image.resize(n);
    // Padded by kChunk slots far away, which search() reads past a cell's end and never keeps.
    for (std::vector<Real>* v : {&g.x, &g.y, &g.z, &g.r}) {
        v->resize(n + kChunk);
        std::fill(v->begin() + n, v->end(), v == &g.r ? 0 : std::numeric_limits<Real>::infinity());
    }
    found_.resize(team);
    for (Found& f : found_) {
        f.nonFinite = f.drifted = -1;
        f.seconds = -1;  // not timed (a build outside a run)
    }
    countI_.resize(team * n);
    if (searchShare_.size() != team + 1 || searchShare_[team] != n) {
        searchShare_.resize(team + 1);
        for (std::size_t t = 0; t <= team; ++t) searchShare_[t] = n * t / team;
    }
    refPos_.resize(n);
}

void Collider::binCount(Scene& scene, int t, std::size_t begin, std::size_t end) {
    // Each particle's periodic image m = floor(u / L) of its position u relative to lo, its
    // position wrapped into the periodic cell, u - m L, and its cell, counted per cell.
    const Particles& p = scene.particles;
    Grid& g = grid_;
    const int stride[3] = {1, g.nc[0], g.nc[0] * g.nc[1]};
    Real invL[3], perCell[3];  // (multiplications, not divisions, per particle)
    for (int a = 0; a < 3; ++a) {
        invL[a] = g.periodic ? 1 / g.L[a] : 0;
        perCell[a] = g.nc[a] / g.extent[a];
    }
    std::int32_t* count = g.cellCount.data() + t * g.nCells;
    Found& mine = found_[t];
    for (std::size_t i = begin; i < end; ++i) {
        std::int32_t c = 0;
        for (int a = 0; a < 3; ++a) {
            Real u = p.pos[i][a] - g.lo[a];
            g.imageOf[i][a] = 0;
            if (!std::isfinite(u)) {  // a cell index of a non-finite position is undefined
                if (mine.nonFinite < 0) mine.nonFinite = static_cast<std::int64_t>(i);
                u = 0;
            } else if (g.periodic) {
                const Real m = std::floor(u * invL[a]);
                if (std::abs(m) < kMaxImage) {
                    g.imageOf[i][a] = static_cast<std::int32_t>(m);
                    u -= g.L[a] * m;
                } else {
                    if (mine.drifted < 0) mine.drifted = static_cast<std::int64_t>(i);
                    u = 0;
                }
            }
            g.wrappedOf[i][a] = u;
            g.coordsOf[i][a] = std::min(std::max(static_cast<int>(u * perCell[a]), 0), g.nc[a] - 1);
            c += g.coordsOf[i][a] * stride[a];
        }
        g.cellOf[i] = c;
        ++count[c];
    }
    std::fill(countI_.begin() + t * p.size(), countI_.begin() + (t + 1) * p.size(), 0);  // for search()
}

void Collider::binOffsets(Scene& scene) {
    // Unfit particles reported here, on one thread; then each cell's slots: cell by cell, and in
    // a cell thread by thread (the particles in index order, whatever the thread count).
    for (const Found& f : found_) {
        if (f.nonFinite >= 0) scene.unstable(f.nonFinite, "has a non-finite position");
        if (f.drifted >= 0)
            scene.unstable(f.drifted, "has drifted more than 2^29 periodic cells from the origin (image shifts are "
                                      "32-bit)");
    }
    placesByThread(grid_.cellCount, grid_.nCells, found_.size(), grid_.cellStart.data());
}

void Collider::binPlace(const Scene& scene, int t, std::size_t begin, std::size_t end) {
    const Particles& p = scene.particles;
    Grid& g = grid_;
    std::int32_t* next = g.cellCount.data() + t * g.nCells;
    for (std::size_t i = begin; i < end; ++i) {
        const std::int32_t k = next[g.cellOf[i]]++;
        g.cellList[k] = static_cast<std::int32_t>(i);
        g.coords[k] = g.coordsOf[i];
        g.image[k] = g.imageOf[i];
        g.x[k] = g.wrappedOf[i][0];
        g.y[k] = g.wrappedOf[i][1];
        g.z[k] = g.wrappedOf[i][2];
        g.r[k] = p.radius[i];
    }
}

void Collider::search(std::size_t begin, std::size_t end, Found& out, std::int32_t* countI) const {
    // The candidate pairs of the slots [begin, end) of cellList (a thread's share, in cell order),
    // unsorted, i < j, counted per i in countI; it throws nothing (it runs on every thread). Each pair
    // is found once, from the particle whose neighbour holds the other in the forward half of the 3³
    // stencil (its own cell: the slots after it), and its image comes from the wrap that puts that
    // cell next to its own, not from a rounding per candidate. A cell farther than the particle's
    // longest reach, r_i + a_max + skin, is skipped: about half of them for the bench packing. (A
    // rounding that shortens a gap keeps a cell; one that lengthened it would drop a pair at exactly
    // its reach, which comes no nearer than touching before the next rebuild.) The cells visited are
    // collected first, a row's consecutive cells along x as one slot range (Grid::xRuns: 5 ranges
    // for the forward half where there were 14 cells), and their slots read in chunks of kChunk, the
    // candidates kept without a branch: few mispredicted branches per particle, where a loop over a
    // cell's few particles and a test per cell cost one each (a cell holds 1.5 particles in the bench
    // packing, a row about 4.5: a chunk of 8 covers it where it covered one cell).
    const Grid& g = grid_;
    const std::int32_t* list = g.cellList.data();
    const Real* xs = g.x.data();
    const Real* ys = g.y.data();
    const Real* zs = g.z.data();
    const Real* rs = g.r.data();
    out.pairs.clear();
    out.shifts.clear();
    std::vector<Candidate>& mine = out.scratch;
    struct Visit {
        std::int32_t first, last;
        Real by[3];
        std::int32_t wrap[3];
    };
    for (std::size_t at = begin; at < end; ++at) {
        const std::int32_t s = static_cast<std::int32_t>(at);
        const std::array<std::int32_t, 3>& c = g.coords[at];
        const Real reachI = rs[s] + skin;
        const Real reachMax = reachI + aMax_;
        const Real farthest2 = reachMax * reachMax;
        Real gap2[3][3];  // per axis: the squared distance to the cell below, at, above
        const Real u[3] = {xs[s], ys[s], zs[s]};
        for (int a = 0; a < 3; ++a) {
            const Real below = std::max(Real(0), u[a] - c[a] * g.edge[a]);
            const Real above = std::max(Real(0), (c[a] + 1) * g.edge[a] - u[a]);
            gap2[a][0] = below * below;
            gap2[a][1] = 0;
            gap2[a][2] = above * above;
        }
        const Grid::Near* const ny = g.near[1].data();
        const Grid::Near* const nz = g.near[2].data();
        const Grid::XRuns* const rows = g.xRuns.data() + 4 * c[0];
        Visit visits[15];  // the 5 forward rows, at most 3 runs each
        int nv = 0;
        // The rows of the forward half: (z, y) after (0, 0), whole, and the particle's own row from
        // the slot after it; in each the cells within reach, run by run.
        for (std::int32_t kz = g.nearStart[2][c[2]]; kz < g.nearStart[2][c[2] + 1]; ++kz)
            for (std::int32_t ky = g.nearStart[1][c[1]]; ky < g.nearStart[1][c[1] + 1]; ++ky) {
                const Grid::Near &ez = nz[kz], &ey = ny[ky];
                const int row = 3 * ez.side + ey.side;  // > 0: forward (z, y)
                if (row < 0) continue;
                const Real gyz = gap2[2][ez.side + 1] + gap2[1][ey.side + 1];
                if (!(gyz < farthest2)) continue;
                const int reach = (row > 0 && gyz + gap2[0][0] < farthest2) | (gyz + gap2[0][2] < farthest2) << 1;
                const Grid::XRuns& runs = rows[reach];
                const std::int32_t base = ez.offset + ey.offset;
                for (int q = 0; q < runs.count; ++q) {
                    const Grid::XRun& x = runs.run[q];
                    visits[nv++] = {row == 0 && q == 0 ? s + 1 : g.cellStart[base + x.first], g.cellStart[base + x.end],
                                    {x.by, ey.by, ez.by}, {x.wrap, ey.wrap, ez.wrap}};
                }
            }
        std::size_t kept = 0;
        for (int v = 0; v < nv; ++v) {
            const Visit& cv = visits[v];
            const Real xi = xs[s] - cv.by[0], yi = ys[s] - cv.by[1], zi = zs[s] - cv.by[2];  // i seen from the image
            if (mine.size() < kept + static_cast<std::size_t>(cv.last - cv.first) + kChunk)
                mine.resize(2 * (kept + (cv.last - cv.first) + kChunk));
            for (std::int32_t k = cv.first; k < cv.last; k += kChunk) {
                unsigned hit = chunkHits(xs + k, ys + k, zs + k, rs + k, xi, yi, zi, reachI);
                if (cv.last - k < kChunk) hit &= (1u << (cv.last - k)) - 1;
                for (; hit; hit &= hit - 1) mine[kept++] = Candidate{k + __builtin_ctz(hit), v};
            }
        }
        const std::int32_t i = list[s];
        for (std::size_t m = 0; m < kept; ++m) {
            const std::int32_t q = mine[m].slot, j = list[q];
            // x_i - x_j + s L is i minus j's neighbouring image: s = image_j - image_i - wrap,
            // negated for the pair turned to i < j.
            ImageShift sh{{0, 0, 0}};
            if (g.periodic)
                for (int a = 0; a < 3; ++a) sh.s[a] = g.image[q][a] - g.image[s][a] - visits[mine[m].visit].wrap[a];
            if (j < i)
                for (std::int32_t& x : sh.s) x = -x;
            out.pairs.push_back({std::min(i, j), std::max(i, j)});
            out.shifts.push_back(sh);
            ++countI[std::min(i, j)];
        }
    }
}

void Collider::balanceSearch() {
    // The search's work goes with the slots, but a slot that another core binned costs this VM
    // about 3 times as much to read (its cache lines move), and the binning follows the
    // InteractionLoop's shares: so the slots are shared by the threads' measured speeds, moved
    // halfway to the shares that would have made the last search end together on all threads
    // (the list does not depend on them). Equal shares at first (frame).
    const std::size_t team = found_.size();
    std::vector<std::size_t>& b = searchShare_;
    const std::size_t n = b[team];
    double total = 0;
    std::vector<double>& speed = searchSpeed_;
    speed.resize(team);
    for (std::size_t t = 0; t < team; ++t) {
        if (found_[t].seconds < 0) return;  // not timed (outside a run)
        speed[t] = static_cast<double>(std::max<std::size_t>(b[t + 1] - b[t], 1)) / std::max(found_[t].seconds, 1e-9);
        total += speed[t];
    }
    double sum = 0;
    for (std::size_t t = 1; t < team; ++t) {
        sum += speed[t - 1];
        const double target = static_cast<double>(n) * sum / total;
        b[t] = static_cast<std::size_t>(std::llround(0.5 * (static_cast<double>(b[t]) + target)));
        b[t] = std::min(std::max(b[t], b[t - 1]), n);
    }
}

void Collider::sortOffsets(Scene& scene) {
    // The pairs sorted by (i, j), first counted by i: the places of each i's pairs, thread by
    // thread (their order within an i is made by sortRange).
    const std::size_t n = scene.particles.size();
    firstOf_.resize(n + 1);
    placesByThread(countI_, n, found_.size(), firstOf_.data());
    const auto total = static_cast<std::size_t>(firstOf_[n]);
    balanceSearch();  // for the next build
    fresh_.resize(total);
    freshShift_.resize(total);
    scene.contacts.prepareMerge(total);
}

void Collider::place(int t, std::size_t n) {
    const Found& f = found_[t];
    std::int32_t* next = countI_.data() + t * n;
    for (std::size_t k = 0; k < f.pairs.size(); ++k) {
        const std::int32_t to = next[f.pairs[k].i]++;
        fresh_[to] = f.pairs[k];
        freshShift_[to] = f.shifts[k];
    }
}

void Collider::sortRange(Scene& scene, std::size_t begin, std::size_t end) {
    // The particles [begin, end): each i's few pairs sorted by j, their history taken over, and
    // their positions kept as the build's reference.
    for (std::size_t i = begin; i < end; ++i)
        for (std::int32_t k0 = firstOf_[i], k = k0 + 1; k < firstOf_[i + 1]; ++k)
            for (std::int32_t m = k; m > k0 && fresh_[m].j < fresh_[m - 1].j; --m) {
                std::swap(fresh_[m], fresh_[m - 1]);
                std::swap(freshShift_[m], freshShift_[m - 1]);
            }
    scene.contacts.mergeRange(fresh_, firstOf_[begin], firstOf_[end], static_cast<std::int32_t>(begin),
                              static_cast<std::int32_t>(end));
    std::copy(scene.particles.pos.begin() + begin, scene.particles.pos.begin() + end, refPos_.begin() + begin);
}

void Collider::adopt(Scene& scene) {
    scene.contacts.adopt(fresh_, freshShift_);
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

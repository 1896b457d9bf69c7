#include "Collider.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "../core/StateFile.hpp"
#include "../core/Validate.hpp"

namespace healdem {

namespace {
// Image shifts are held in 32 bits: a pair may be at most this many cells apart.
constexpr Real kMaxShift = Real(1 << 30);
}  // namespace

void Collider::start(Scene& scene) {
    const Particles& p = scene.particles;
    if (skin == 0) {
        Real sum = 0;
        for (Real a : p.radius) sum += a;
        skin = 0.2 * sum / static_cast<Real>(p.size());
    }
    requireSkin(skin);
    requireRebuildEvery(rebuildEvery);
    checkCell(scene);
    if (!lanes_.empty()) sinceBuild_ = lanes_[0].since;  // counted by the last run
    if (needsRebuild(scene)) {
        build(scene);
    } else {
        buildNear(scene);  // walls may have been set or moved since (and state files do not keep it)
    }
    lanes_.assign(scene.threads, Lane{{Watch(), Watch()}, sinceBuild_, 0});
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
    buildNear(scene);  // a wall moved by hand
    if (skin == builtSkin_) return;
    if (skin == 0) {
        skin = builtSkin_;  // auto: the skin the first start chose
        return;
    }
    checkCell(scene);  // acts from the next build
}

void Collider::action(Scene& scene) {
    Lane& me = lanes_[scene.rank()];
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
        scene.serial([&] { build(scene); });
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
    const Particles& p = scene.particles;
    const std::size_t n = p.size();
    for (std::size_t i = 0; i < n; ++i)  // a cell index of a non-finite position is undefined
        if (!isFinite(p.pos[i])) scene.unstable(i, "has a non-finite position");
    const bool periodic = scene.cell.enabled;
    const Vector3r L = scene.cell.size;
    const Real aMax = *std::max_element(p.radius.begin(), p.radius.end());
    Real h = 2 * aMax + skin;  // cell edge >= the longest listed distance

    // Cell grid over the periodic cell, or over the particles' bounding box.
    Vector3r lo, extent;
    if (periodic) {
        lo.setZero();
        extent = L;
    } else {
        lo = p.pos[0];
        Vector3r hi = p.pos[0];
        for (const Vector3r& x : p.pos) {
            lo = lo.cwiseMin(x);
            hi = hi.cwiseMax(x);
        }
        extent = (hi - lo).cwiseMax(Vector3r::Constant(h));
        // Keep the cell count near N at most (sparse scenes would otherwise waste memory).
        while ((extent / h).array().floor().prod() > 8.0 * static_cast<Real>(n) + 27) h *= 1.5;
    }
    int nc[3];
    for (int a = 0; a < 3; ++a) nc[a] = std::max(1, static_cast<int>(std::floor(extent[a] / h)));
    auto cellCoord = [&](const Vector3r& x, int a) {
        Real u = x[a] - lo[a];
        if (periodic) u -= L[a] * std::floor(u / L[a]);
        const int c = static_cast<int>(u / extent[a] * nc[a]);
        return std::min(std::max(c, 0), nc[a] - 1);
    };
    const std::size_t nCells = static_cast<std::size_t>(nc[0]) * nc[1] * nc[2];
    std::vector<std::int32_t> cellOf(n), cellStart(nCells + 1, 0), cellList(n);
    for (std::size_t i = 0; i < n; ++i) {
        const Vector3r& x = p.pos[i];
        cellOf[i] = (cellCoord(x, 0) * nc[1] + cellCoord(x, 1)) * nc[2] + cellCoord(x, 2);
        ++cellStart[cellOf[i] + 1];
    }
    for (std::size_t c = 0; c < nCells; ++c) cellStart[c + 1] += cellStart[c];
    {
        std::vector<std::int32_t> fill(cellStart.begin(), cellStart.end() - 1);
        for (std::size_t i = 0; i < n; ++i) cellList[fill[cellOf[i]]++] = static_cast<std::int32_t>(i);
    }
    // Neighbour offsets per axis, without duplicates when an axis has fewer than 3 cells.
    std::vector<int> offsets[3];
    for (int a = 0; a < 3; ++a) {
        for (int d = -1; d <= 1; ++d) {
            if (!periodic && nc[a] == 1 && d != 0) continue;
            const int o = periodic ? ((d % nc[a]) + nc[a]) % nc[a] : d;
            if (periodic && std::find(offsets[a].begin(), offsets[a].end(), o) != offsets[a].end()) continue;
            offsets[a].push_back(o);
        }
    }

    std::vector<Pair> fresh;
    std::vector<ImageShift> freshShift;
    fresh.reserve(scene.contacts.size() + n);
    freshShift.reserve(scene.contacts.size() + n);
    struct Candidate {
        Pair pair;
        ImageShift shift;
    };
    std::vector<Candidate> mine;
    for (std::size_t i = 0; i < n; ++i) {
        const Vector3r& xi = p.pos[i];
        const int c[3] = {cellCoord(xi, 0), cellCoord(xi, 1), cellCoord(xi, 2)};
        mine.clear();
        for (int ox : offsets[0]) {
            int cx = periodic ? (c[0] + ox) % nc[0] : c[0] + ox;
            if (cx < 0 || cx >= nc[0]) continue;
            for (int oy : offsets[1]) {
                int cy = periodic ? (c[1] + oy) % nc[1] : c[1] + oy;
                if (cy < 0 || cy >= nc[1]) continue;
                for (int oz : offsets[2]) {
                    int cz = periodic ? (c[2] + oz) % nc[2] : c[2] + oz;
                    if (cz < 0 || cz >= nc[2]) continue;
                    const int cell = (cx * nc[1] + cy) * nc[2] + cz;
                    for (std::int32_t k = cellStart[cell]; k < cellStart[cell + 1]; ++k) {
                        const std::int32_t j = cellList[k];
                        if (j <= static_cast<std::int32_t>(i)) continue;
                        Vector3r r = xi - p.pos[j];
                        Candidate cand{{static_cast<std::int32_t>(i), j}, {{0, 0, 0}}};
                        if (periodic) {
                            for (int a = 0; a < 3; ++a) {
                                const Real s = -std::round(r[a] / L[a]);
                                if (!(std::abs(s) < kMaxShift))
                                    scene.unstable(i, "has drifted " + sig6(std::abs(s)) + " periodic cells from "
                                                      "particle " + std::to_string(j) + " (at most 2^30)");
                                cand.shift.s[a] = static_cast<std::int32_t>(s);
                                r[a] += s * L[a];
                            }
                        }
                        const Real reach = p.radius[i] + p.radius[j] + skin;
                        if (r.squaredNorm() < reach * reach) mine.push_back(cand);
                    }
                }
            }
        }
        std::sort(mine.begin(), mine.end(), [](const Candidate& a, const Candidate& b) { return a.pair < b.pair; });
        for (const Candidate& c : mine) {
            fresh.push_back(c.pair);
            freshShift.push_back(c.shift);
        }
    }
    scene.contacts.merge(std::move(fresh), std::move(freshShift));
    refPos_ = p.pos;
    builtSkin_ = skin;
    buildNear(scene);
    sinceBuild_ = 0;
    for (Lane& l : lanes_) l.since = 0;
    ++rebuilds_;
}

void Collider::save(StateWriter& w) const {
    w.real("collider.skin", skin);
    w.integer("collider.rebuild_every", rebuildEvery);
    w.vectors("collider.reference_positions", refPos_);
    w.integer("collider.rebuilds", rebuilds_);
    w.integer("collider.since_build", lanes_.empty() ? sinceBuild_ : lanes_[0].since);
}
void Collider::load(StateReader& r) {
    skin = r.real("collider.skin");
    rebuildEvery = r.integer("collider.rebuild_every");
    refPos_ = r.vectors("collider.reference_positions");
    rebuilds_ = r.integer("collider.rebuilds");
    sinceBuild_ = r.integer("collider.since_build");
    builtSkin_ = skin;  // the skin of the saved list (a skin set after its build acts from the next)
    lanes_.clear();
}

}  // namespace healdem

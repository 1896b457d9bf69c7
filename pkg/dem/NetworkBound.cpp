#include "NetworkBound.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "HealMat.hpp"
#include "Ip2_HealMat_HealMat_HealPhys.hpp"
#include "../core/Scene.hpp"

namespace healdem {

std::vector<Spring> networkSprings(const Scene& s) {
    const Particles& p = s.particles;
    const ContactStore& c = s.contacts;
    // The stiffnesses per material pair and per (wall, material), mixed once.
    const std::size_t nm = s.materials.size();
    std::vector<Real> kn(nm * nm), ks(nm * nm), knWall(s.walls.size() * nm), ksWall(s.walls.size() * nm);
    for (std::size_t a = 0; a < nm; ++a) {
        for (std::size_t b = 0; b < nm; ++b) {
            const HealPhys u = Ip2_HealMat_HealMat_HealPhys::go(healMat(s, a), healMat(s, b), 1);
            kn[a * nm + b] = u.k2, ks[a * nm + b] = u.mu > 0 ? u.kt : Real(0);
        }
        for (std::size_t w = 0; w < s.walls.size(); ++w) {
            const HealPhys u = Ip2_HealMat_Wall_HealPhys::go(healMat(s, a), s.walls[w], 1);
            knWall[w * nm + a] = u.k2, ksWall[w * nm + a] = u.mu > 0 ? u.kt : Real(0);
        }
    }
    std::vector<Spring> springs;
    springs.reserve(c.size());
    for (std::size_t k = 0; k < c.size(); ++k) {
        const Pair& pr = c.pairs[k];
        Vector3r rij = p.pos[pr.i] - p.pos[pr.j];
        if (s.cell.enabled)
            for (int a = 0; a < 3; ++a) rij[a] += c.shift[k].s[a] * s.cell.size[a];
        const Real sumR = p.radius[pr.i] + p.radius[pr.j], d2 = rij.squaredNorm();
        if (!(d2 < sumR * sumR) || !(d2 > 0)) continue;
        const std::size_t m = p.material[pr.i] * nm + p.material[pr.j];
        springs.push_back({pr.i, pr.j, rij / std::sqrt(d2), kn[m], ks[m]});
    }
    for (std::size_t w = 0; w < s.walls.size(); ++w) {
        const Wall& wall = s.walls[w];
        for (std::int32_t i = 0; i < static_cast<std::int32_t>(p.size()); ++i) {  // (near lists are not saved)
            if (!((p.pos[i][wall.axis] - wall.position) * wall.inwardSign() < p.radius[i])) continue;
            const std::size_t m = w * nm + p.material[i];
            springs.push_back({i, -1, wall.inwardNormal(), knWall[m], ksWall[m]});
        }
    }
    return springs;
}

Real gershgorinTimeStep(const std::vector<Spring>& springs, const std::vector<Real>& mass) {
    std::vector<Real> row(mass.size(), 0);
    for (const Spring& c : springs) {
        const Real k = std::max(c.kn, c.ks);
        row[c.i] += k / mass[c.i];
        if (c.j < 0) continue;
        row[c.j] += k / mass[c.j];
        const Real off = k / std::sqrt(mass[c.i] * mass[c.j]);
        row[c.i] += off;
        row[c.j] += off;
    }
    const Real lambda = row.empty() ? 0 : *std::max_element(row.begin(), row.end());
    return lambda > 0 ? 2 / std::sqrt(lambda) : std::numeric_limits<Real>::infinity();
}

Real networkTimeStep(const std::vector<Spring>& springs, const std::vector<Real>& mass, int iterations) {
    if (springs.empty()) return std::numeric_limits<Real>::infinity();
    const std::size_t n = mass.size();
    std::vector<Real> invSqrtM(n);
    for (std::size_t i = 0; i < n; ++i) invSqrtM[i] = 1 / std::sqrt(mass[i]);
    // A fixed pseudo-random start (splitmix64 in [-1, 1)): a part along every mode.
    std::vector<Vector3r> x(n), y(n);
    std::uint64_t state = 0x9E3779B97F4A7C15ull;
    for (std::size_t i = 0; i < n; ++i)
        for (int a = 0; a < 3; ++a) {
            std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
            z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
            z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
            x[i][a] = Real((z ^ (z >> 31)) >> 11) * Real(0x1p-52) - 1;
        }
    auto normalise = [&](std::vector<Vector3r>& v) {
        Real s = 0;
        for (const Vector3r& e : v) s += e.squaredNorm();
        for (Vector3r& e : v) e /= std::sqrt(s);
    };
    normalise(x);
    Real lambda = 0;
    for (int it = 0; it < iterations; ++it) {
        std::fill(y.begin(), y.end(), Vector3r::Zero());
        for (const Spring& c : springs) {  // y = M^-1/2 K M^-1/2 x
            Vector3r rel = x[c.i] * invSqrtM[c.i];
            if (c.j >= 0) rel -= x[c.j] * invSqrtM[c.j];
            const Vector3r along = rel.dot(c.n) * c.n;
            const Vector3r f = c.kn * along + c.ks * (rel - along);
            y[c.i] += f * invSqrtM[c.i];
            if (c.j >= 0) y[c.j] -= f * invSqrtM[c.j];
        }
        lambda = 0;
        for (std::size_t i = 0; i < n; ++i) lambda += x[i].dot(y[i]);
        x.swap(y);
        normalise(x);
    }
    return lambda > 0 ? 2 / std::sqrt(lambda) : std::numeric_limits<Real>::infinity();
}

}  // namespace healdem

// The lane transcription of the geometry and the law (dem/LudingLanes.hpp) gives, on one pair and
// on every lane of a batch, the numbers of the scalar functions the engine runs today
// (Ig2_Sphere_Sphere_ScGeom, Law2_ScGeom_HealPhys_Luding), bit for bit, on held-out contacts that
// reach every branch: virgin loading, un/reloading, the δ* limit, the adhesive clamp; stick and
// slip; ξ turned by the series, by the square root, or dropped along n; kt = 0; μ = 0.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

#include "dem/HealMat.hpp"
#include "dem/Ip2_HealMat_HealMat_HealPhys.hpp"
#include "dem/Law2_ScGeom_HealPhys_Luding.hpp"
#include "dem/LudingLanes.hpp"
#include "dem/ScGeom.hpp"

using namespace healdem;

namespace {

struct Case {
    Vector3r rij, vi, vj, wi, wj, xi;
    Real ai, aj, kc, deltaMax;
    HealPhys phys;
};

bool same(Real a, Real b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same(const Vector3r& a, const Vector3r& b) { return same(a[0], b[0]) && same(a[1], b[1]) && same(a[2], b[2]); }
template <class T>
Vector3r lane(const lanes::V3<T>& v, std::size_t l);
template <>
Vector3r lane(const lanes::V3<Real>& v, std::size_t) { return {v.x, v.y, v.z}; }
template <>
Vector3r lane(const lanes::V3<lanes::Batch>& v, std::size_t l) { return {v.x.get(l), v.y.get(l), v.z.get(l)}; }
Real lane(Real v, std::size_t) { return v; }
Real lane(const lanes::Batch& v, std::size_t l) { return v.get(l); }

// Held-out contacts: random pairs of the paper's size, each with its branch forced by its history.
std::vector<Case> cases(int n) {
    std::mt19937_64 rng(20261219);
    std::uniform_real_distribution<Real> u(0, 1);
    auto unit = [&] {
        Vector3r v(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
        return Vector3r(v / v.norm());
    };
    std::vector<Case> out;
    for (int k = 0; k < n; ++k) {
        HealMat m;
        m.kt = (k % 11 == 0) ? 0 : 1;
        m.mu = (k % 13 == 0) ? 0 : (k % 2 ? 1 : 0.3);
        Case c;
        c.ai = 0.004 + 0.002 * u(rng);
        c.aj = 0.004 + 0.002 * u(rng);
        c.phys = Ip2_HealMat_HealMat_HealPhys::go(m, m, contactSize(c.ai, c.aj));
        const Real ds = c.phys.deltaStar;
        const Real delta = ds * (k % 7 == 0 ? 1.0 + 0.2 * u(rng) : u(rng));  // some beyond δ*
        const Vector3r n = unit();
        c.rij = (c.ai + c.aj - delta) * n;
        switch (k % 4) {  // the history: virgin, below δmax, at δ*, deep below δmax (adhesive)
            case 0: c.deltaMax = delta * u(rng); break;
            case 1: c.deltaMax = std::min(ds, delta * (1 + u(rng))); break;
            case 2: c.deltaMax = ds; break;
            default: c.deltaMax = std::min(ds, delta * (3 + 20 * u(rng))); break;
        }
        const Real kcs[] = {0, 1, 5, 50};
        c.kc = kcs[k % 4 == 3 ? 1 + k % 3 : k % 4];
        const Real speed = (k % 5 == 0) ? 1.0 : 0.01;
        c.vi = speed * unit();
        c.vj = speed * unit();
        c.wi = 2 * unit();
        c.wj = 2 * unit();
        // ξ: in the plane (eps = 0), barely out of it (the series), well out (the root), along n.
        Vector3r t = unit();
        t -= t.dot(n) * n;
        t /= t.norm();
        const Real tilt[] = {0, 1e-9, 1e-4, 0.3};
        const Real len = 1e-5 * (k % 3 == 0 ? 100 : 1) * u(rng);
        c.xi = (k % 17 == 0) ? Vector3r(len * n) : Vector3r(len * (t + tilt[k % 4] * n));
        out.push_back(c);
    }
    return out;
}

struct Reference {
    ScGeom g;
    LudingForce f;
    HealHistory h;
};

Reference scalar(const Case& c, Real dt) {
    Reference r{};
    Ig2_Sphere_Sphere_ScGeom::go<true, true>(c.rij, c.ai, c.aj, c.vi, c.vj, c.wi, c.wj, r.g);
    r.h.deltaMax = c.deltaMax;
    r.h.xi = c.xi;
    Law2_ScGeom_HealPhys_Luding::go<AllEffects>(r.g, c.phys, c.kc, dt, r.h, r.f);
    return r;
}

template <class T, class Get>
T gather(const Case* c, std::size_t w, Get get) {
    if constexpr (std::is_same_v<T, Real>) {
        return get(c[0]);
    } else {
        alignas(64) Real v[lanes::kWidth];
        for (std::size_t k = 0; k < w; ++k) v[k] = get(c[k]);
        return T::load_aligned(v);
    }
}
template <class T, class Get>
lanes::V3<T> gather3(const Case* c, std::size_t w, Get get) {
    return {gather<T>(c, w, [&](const Case& x) { return get(x)[0]; }),
            gather<T>(c, w, [&](const Case& x) { return get(x)[1]; }),
            gather<T>(c, w, [&](const Case& x) { return get(x)[2]; })};
}

template <class T>
lanes::Contact<T> run(const Case* c, std::size_t w, Real dt) {
    lanes::Contact<T> l{};
    l.rij = gather3<T>(c, w, [](const Case& x) { return x.rij; });
    l.vij = gather3<T>(c, w, [](const Case& x) { return x.vi; }) - gather3<T>(c, w, [](const Case& x) { return x.vj; });
    l.wi = gather3<T>(c, w, [](const Case& x) { return x.wi; });
    l.wj = gather3<T>(c, w, [](const Case& x) { return x.wj; });
    l.xi = gather3<T>(c, w, [](const Case& x) { return x.xi; });
    l.ai = gather<T>(c, w, [](const Case& x) { return x.ai; });
    l.aj = gather<T>(c, w, [](const Case& x) { return x.aj; });
    l.k1 = gather<T>(c, w, [](const Case& x) { return x.phys.k1; });
    l.kt = gather<T>(c, w, [](const Case& x) { return x.phys.kt; });
    l.gammaN = gather<T>(c, w, [](const Case& x) { return x.phys.gamma_n; });
    l.gammaT = gather<T>(c, w, [](const Case& x) { return x.phys.gamma_t; });
    l.mu = gather<T>(c, w, [](const Case& x) { return x.phys.mu; });
    l.deltaStar = gather<T>(c, w, [](const Case& x) { return x.phys.deltaStar; });
    l.slope = gather<T>(c, w, [](const Case& x) { return x.phys.plasticSlope; });
    l.kc = gather<T>(c, w, [](const Case& x) { return x.kc; });
    l.deltaMax = gather<T>(c, w, [](const Case& x) { return x.deltaMax; });
    lanes::geometry<true, true>(l);
    lanes::normal<AllEffects>(l);
    lanes::tangential<AllEffects>(l, T(dt));
    return l;
}

template <class T>
void expectSameAsScalar(const std::vector<Case>& all, std::vector<int>& branches, int& slips) {
    const Real dt = 5e-6;
    const std::size_t w = std::is_same_v<T, Real> ? 1 : lanes::kWidth;
    for (std::size_t k0 = 0; k0 + w <= all.size(); k0 += w) {
        const lanes::Contact<T> l = run<T>(&all[k0], w, dt);
        for (std::size_t j = 0; j < w; ++j) {
            const Reference r = scalar(all[k0 + j], dt);
            const std::size_t k = k0 + j;
            ASSERT_TRUE(same(lane(l.delta, j), r.g.delta)) << "delta, case " << k;
            ASSERT_TRUE(same(lane(l.normal, j), r.g.normal)) << "normal, case " << k;
            ASSERT_TRUE(same(lane(l.vt, j), r.g.vt)) << "vt, case " << k;
            ASSERT_TRUE(same(lane(l.deltaDot, j), r.g.deltaDot)) << "deltaDot, case " << k;
            ASSERT_TRUE(same(lane(l.armI, j), r.g.armI) && same(lane(l.armJ, j), r.g.armJ)) << "arms, case " << k;
            ASSERT_TRUE(same(lane(l.fn, j), r.f.fn)) << "fn, case " << k;
            ASSERT_EQ(static_cast<int>(lane(l.branch, j)), static_cast<int>(r.f.branch)) << "branch, case " << k;
            ASSERT_TRUE(same(lane(l.deltaMax, j), r.h.deltaMax)) << "deltaMax, case " << k;
            ASSERT_TRUE(same(lane(l.ft, j), r.f.ft)) << "ft, case " << k;
            ASSERT_TRUE(same(lane(l.xi, j), r.h.xi)) << "xi, case " << k;
            ++branches[static_cast<int>(r.f.branch)];
            slips += r.f.slip;
        }
    }
}

}  // namespace

TEST(Lanes, OnePairGivesTheScalarLawsNumbersBitForBit) {
    const std::vector<Case> all = cases(4000);
    std::vector<int> branches(5, 0);
    int slips = 0;
    expectSameAsScalar<Real>(all, branches, slips);
    for (int b = 1; b <= 4; ++b) EXPECT_GT(branches[b], 50) << "branch " << b << " was not reached";
    EXPECT_GT(slips, 100);
    EXPECT_LT(slips, 3900);
}

TEST(Lanes, EveryLaneOfABatchGivesTheScalarLawsNumbersBitForBit) {
    const std::vector<Case> all = cases(4000);
    std::vector<int> branches(5, 0);
    int slips = 0;
    expectSameAsScalar<lanes::Batch>(all, branches, slips);
    EXPECT_GT(branches[4], 50);
}

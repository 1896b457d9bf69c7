// Normal force of Luding's law (MODEL.md "Normal force"), against the paper's closed forms.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "LawHarness.hpp"

using namespace healdem;
using healdem::test::LawHarness;
using healdem::test::ramp;

TEST(NormalForce, VirginLoadingIsK1Delta) {
    LawHarness c;
    for (Real d : ramp(c.deltaStar() / 1000, c.deltaStar() * 0.999, 500)) {
        const LudingForce f = c.at(d);
        EXPECT_NEAR(f.fn, c.mat.k1 * d, 1e-14 * c.mat.k1 * d);
        EXPECT_EQ(f.branch, Branch::Loading);
    }
}

TEST(NormalForce, LimitBranchPastDeltaStarIsReversibleK2) {
    LawHarness c;
    const Real ds = c.deltaStar(), df = c.deltaF();
    std::vector<Real> path = ramp(0, 1.5 * ds, 300);
    for (Real d : ramp(1.5 * ds, 1.1 * ds, 100)) path.push_back(d);
    for (Real d : ramp(1.1 * ds, 2.0 * ds, 100)) path.push_back(d);
    for (Real d : path) {
        const LudingForce f = c.at(d);
        if (d > ds * (1 + 1e-12)) {
            EXPECT_NEAR(f.fn, c.mat.k2 * (d - df), 1e-12 * c.mat.k2 * d) << "delta=" << d;
            EXPECT_EQ(f.branch, Branch::Limit);
            EXPECT_DOUBLE_EQ(c.hist.deltaMax, ds);  // δmax is capped at δ*
        }
    }
}

TEST(NormalForce, ContinuousAtEveryBranchChange) {
    // A path visiting every branch: virgin loading, unloading, the adhesive branch, reloading,
    // loading past δ*, and unloading to separation. Every branch has slope <= max(k2, kc), so a
    // step of the force larger than that times the step of δ is a jump.
    for (Real kc : {0.0, 1.0, 5.0, 100.0}) {
        HealMat m;
        m.kc = kc;
        LawHarness c(m);
        const Real ds = c.deltaStar();
        std::vector<Real> path;
        for (auto seg : {std::pair<Real, Real>{0, 0.6 * ds}, {0.6 * ds, 0.05 * ds}, {0.05 * ds, 0.3 * ds},
                         {0.3 * ds, 0.1 * ds}, {0.1 * ds, 1.6 * ds}, {1.6 * ds, 1e-9 * ds}}) {
            const std::vector<Real> r = ramp(seg.first, seg.second, 20000);
            path.insert(path.end(), r.begin() + 1, r.end());
        }
        std::vector<bool> seen(5, false);
        Real prevF = 0, prevD = 0;
        for (Real d : path) {
            const LudingForce f = c.at(d);
            seen[static_cast<int>(f.branch)] = true;
            const Real bound = std::max(c.mat.k2, kc) * std::abs(d - prevD) * (1 + 1e-9) + 1e-18;
            ASSERT_LE(std::abs(f.fn - prevF), bound) << "kc=" << kc << " delta=" << d;
            prevF = f.fn;
            prevD = d;
        }
        for (Branch b : {Branch::Loading, Branch::Unloading, Branch::Limit, Branch::Adhesive})
            EXPECT_TRUE(seen[static_cast<int>(b)]) << "kc=" << kc << " never visited branch " << static_cast<int>(b);
    }
}

TEST(NormalForce, MinimumOnUnloadingFromDeltaStarIsPaperEq2) {
    // Herbst & Luding 2008 eq. 2: f_c,max = -kc k2 δf / (kc + k2), saturating at -k2 δf, reached
    // where the limit branch k2(δ - δf) meets the adhesive branch -kc δ. Unload from δ* through
    // that point: the force equals f_c,max there and is never lower anywhere.
    for (Real kc : {0.2, 1.0, 5.0, 50.0, 1e4}) {
        HealMat m;
        m.kc = kc;
        LawHarness c(m);
        const Real ds = c.deltaStar(), k2 = c.mat.k2, df = c.deltaF();
        const Real expected = -kc * k2 * df / (kc + k2);
        const Real dMin = k2 * df / (k2 + kc);
        for (Real d : ramp(0, ds, 1000)) c.at(d);
        std::vector<Real> path = ramp(ds, 0, 100000);
        path.insert(std::lower_bound(path.begin(), path.end(), dMin, std::greater<Real>()), dMin);
        Real fMin = 0, fAtMin = 0;
        for (Real d : path) {
            const Real f = c.at(d).fn;
            fMin = std::min(fMin, f);
            if (d == dMin) fAtMin = f;
        }
        EXPECT_NEAR(fAtMin, expected, 1e-12 * k2 * df) << "kc=" << kc;
        EXPECT_GE(fMin, expected - 1e-12 * k2 * df) << "kc=" << kc;
    }
}

TEST(NormalForce, ReloadingFromAdhesiveBranchFollowsLineThroughCurrentPoint) {
    LawHarness c;
    const Real ds = c.deltaStar(), k1 = c.mat.k1, k2 = c.mat.k2, kc = c.kc;
    for (Real d : ramp(0, 0.8 * ds, 800)) c.at(d);
    // Unload until deep on the adhesive branch.
    Real dA = 0;
    for (Real d : ramp(0.8 * ds, 0.2 * ds, 600)) {
        const LudingForce f = c.at(d);
        dA = d;
        if (d < 0.25 * ds) { ASSERT_EQ(f.branch, Branch::Adhesive); }
    }
    const Real fA = -kc * dA;
    // Reload: all points lie on one straight line through (δa, -kc δa) ...
    std::vector<std::pair<Real, Real>> pts;
    for (Real d : ramp(dA, ds, 4000)) {
        const LudingForce f = c.at(d);
        if (f.branch == Branch::Unloading && d > dA) pts.push_back({d, f.fn});
        if (f.branch == Branch::Loading) { EXPECT_NEAR(f.fn, k1 * d, 1e-12 * k1 * d); }
    }
    ASSERT_GT(pts.size(), 10u);
    const Real slope = (pts.back().second - fA) / (pts.back().first - dA);
    for (auto [d, f] : pts) EXPECT_NEAR(f, fA + slope * (d - dA), 1e-12 * k2 * ds) << "delta=" << d;
    // ... whose slope is k*(δx) = k1 + (k2-k1) δx/δ* at δx, where it meets the virgin line k1 δ
    // (Luding 2008: un/reloading stiffness interpolated by the plastic history).
    const Real dx = (fA - slope * dA) / (k1 - slope);
    EXPECT_NEAR(slope, k1 + (k2 - k1) * dx / ds, 1e-10 * k2);
    EXPECT_LT(slope, k1 + (k2 - k1) * 0.8);  // δmax was lowered on the adhesive branch
}

TEST(NormalForce, DashpotActsOnEveryBranchAfterTheClamp) {
    LawHarness c;
    c.mat.gamma_n = 5e-5;
    c.phys.gamma_n = c.mat.gamma_n;
    const Real ds = c.deltaStar(), rate = 0.3;
    std::vector<std::pair<Real, Real>> legs = {{0, 1.3 * ds}, {1.3 * ds, 0.02 * ds}};
    for (auto [from, to] : legs) {
        const Real dd = from < to ? rate : -rate;
        for (Real d : ramp(from, to, 2000)) {
            if (d <= 0) continue;
            // Same step without the dashpot on a copy of the history gives f_hys.
            HealHistory before = c.hist;
            const LudingForce f = c.at(d, dd);
            HealHistory copy = before;
            LudingForce f0;
            ScGeom g = c.geom;
            g.deltaDot = 0;
            Law2_ScGeom_HealPhys_Luding::go(g, c.phys, c.kc, c.dt, copy, f0);
            EXPECT_DOUBLE_EQ(f.fHys, f0.fHys);
            EXPECT_NEAR(f.fn, f0.fHys + c.mat.gamma_n * dd, 1e-15);
            if (f.branch == Branch::Adhesive) { EXPECT_NEAR(f.fHys, -c.kc * d, 1e-18); }
        }
    }
}

TEST(NormalForce, ContactEndDropsAllHistory) {
    LawHarness c;
    c.at(0.5 * c.deltaStar(), 0, Vector3r(1e-3, 0, 0));
    EXPECT_GT(c.hist.deltaMax, 0);
    EXPECT_GT(c.hist.xi.norm(), 0);
    for (Real d : {0.0, -1e-6}) {
        LudingForce f;
        c.geom.delta = d;
        EXPECT_FALSE(Law2_ScGeom_HealPhys_Luding::go(c.geom, c.phys, c.kc, c.dt, c.hist, f));
        EXPECT_EQ(f.fn, 0);
        EXPECT_EQ(f.ft.norm(), 0);
        EXPECT_EQ(f.branch, Branch::None);
        EXPECT_EQ(c.hist.deltaMax, 0);
        EXPECT_EQ(c.hist.xi.norm(), 0);
    }
    // A new touch starts virgin again.
    EXPECT_NEAR(c.at(1e-5).fn, c.mat.k1 * 1e-5, 1e-18);
}

// Mixing of two materials and of the particles' kc (MODEL.md "Per-particle adhesion and its
// mixing"), and sphere-wall contacts with the wall's own μ and kc, through the LawTester.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "dem/Ip2_HealMat_HealMat_HealPhys.hpp"
#include "LawHarness.hpp"
#include "dem/LawTester.hpp"

using namespace healdem;
using healdem::test::ramp;

namespace {
std::vector<Vector3r> overlapPath(Real contactDistance, const std::vector<Real>& deltas) {
    std::vector<Vector3r> p;
    for (Real d : deltas) p.push_back(Vector3r(0, 0, contactDistance - d));
    return p;
}
}  // namespace

TEST(Mixing, HarmonicMeanOfKc) {
    EXPECT_DOUBLE_EQ(harmonicMean(1, 5), 2.0 * 1 * 5 / 6);
    EXPECT_EQ(harmonicMean(1, 1), 1);
    EXPECT_EQ(harmonicMean(0, 5), 0);
    EXPECT_EQ(harmonicMean(5, 0), 0);
    EXPECT_EQ(harmonicMean(0, 0), 0);
}

TEST(Mixing, TwoMaterialsMixHarmonicallyAndMuByMinimum) {
    HealMat a, b;
    b.k1 = 4;
    b.k2 = 10;
    b.kt = 3;
    b.mu = 0.4;
    b.gamma_n = 1e-4;
    b.gamma_t = 3e-5;
    const Real a12 = 0.004;
    const HealPhys p = Ip2_HealMat_HealMat_HealPhys::go(a, b, a12);
    EXPECT_DOUBLE_EQ(p.k1, 2 * 2.5 * 4 / 6.5);
    EXPECT_DOUBLE_EQ(p.k2, 2 * 5.0 * 10 / 15);
    EXPECT_DOUBLE_EQ(p.kt, 2 * 1.0 * 3 / 4);
    EXPECT_DOUBLE_EQ(p.gamma_n, 2 * 5e-5 * 1e-4 / 1.5e-4);
    EXPECT_DOUBLE_EQ(p.gamma_t, 2 * 1e-5 * 3e-5 / 4e-5);
    EXPECT_EQ(p.mu, 0.4);
    EXPECT_DOUBLE_EQ(p.deltaStar, p.k2 / (p.k2 - p.k1) * 0.05 * a12);
}

TEST(Mixing, LiveKcChangeActsOnTheExistingContactAndKeepsItsHistory) {
    HealMat m;
    m.gamma_n = m.gamma_t = 0;
    LawTester t(m, m, 0.005, 0.004, 5e-6);
    const Real dist = 0.009, a12 = 2 * 0.005 * 0.004 / 0.009, ds = 2 * 0.05 * a12;
    // Load to 0.9 δ*, shear a little (by spinning j once), unload to 0.6 δ*: still repulsive.
    std::vector<Real> path = ramp(0, 0.9 * ds, 500);
    for (Real d : ramp(0.9 * ds, 0.6 * ds, 300)) path.push_back(d);
    std::vector<Vector3r> spinJ(path.size(), Vector3r(0, 0, 0));
    spinJ[200] = Vector3r(3, 0, 0);
    const LawRecord r1 = t.drive(overlapPath(dist, path), {}, spinJ);
    ASSERT_EQ(r1.branch.back(), static_cast<int>(Branch::Unloading));
    const Real deltaMax = t.history().deltaMax;
    const Vector3r xi = t.history().xi;
    ASSERT_GT(xi.norm(), 0);
    EXPECT_NEAR(deltaMax, 0.9 * ds, 1e-12 * ds);

    t.setKcI(5);  // particle i heals: k'c = 2·5·1/(5+1)
    const Real kcNew = 2.0 * 5 * 1 / 6;
    EXPECT_DOUBLE_EQ(t.contactKc(), kcNew);
    // The next step at the same overlap keeps δmax and ξ and the force of the same line.
    const LawRecord r2 = t.drive(overlapPath(dist, {path.back()}), {}, {});
    EXPECT_EQ(t.history().deltaMax, deltaMax);
    EXPECT_EQ(t.history().xi, xi);
    const Real kStar = m.k1 + (m.k2 - m.k1) * deltaMax / ds, d0 = (1 - m.k1 / kStar) * deltaMax;
    EXPECT_NEAR(r2.fn[0], kStar * (path.back() - d0), 1e-14);
    // Unloading further meets the new adhesive branch -k'c δ where the line crosses it.
    const LawRecord r3 = t.drive(overlapPath(dist, ramp(path.back(), 0.05 * ds, 20000)), {}, {});
    std::size_t first = 0;
    while (r3.branch[first] != static_cast<int>(Branch::Adhesive)) ++first;
    const Real dCross = kStar * d0 / (kStar + kcNew), step = (path.back() - 0.05 * ds) / 20000;
    EXPECT_NEAR(r3.delta[first], dCross, step);
    EXPECT_NEAR(r3.fn.back(), -kcNew * 0.05 * ds, 1e-15);
    // A non-adhesive partner switches adhesion off.
    t.setKcJ(0);
    EXPECT_EQ(t.contactKc(), 0);
}

TEST(Walls, WallAdhesionIsUsedUnmixedEvenForNonAdhesiveParticles) {
    HealMat m;
    m.kc = 0;
    m.gamma_n = 0;
    Wall w;
    w.axis = 0;
    w.side = 1;  // x+ wall at x = 0.1, pushing towards -x
    w.position = 0.1;
    w.kc = 20 * m.k2;
    const Real a = 0.005;
    LawTester t(m, w, a, 5e-6);
    const Real df = m.phi_f * 2 * a, ds = m.k2 / (m.k2 - m.k1) * df;  // the wall: a12 = 2a
    EXPECT_DOUBLE_EQ(t.phys().deltaStar, ds);
    EXPECT_EQ(t.contactKc(), w.kc);
    std::vector<Vector3r> pos;
    for (Real d : ramp(0, ds, 1000)) pos.push_back(Vector3r(0.1 - a + d, 0.02, 0.03));
    const Real dMin = m.k2 * df / (m.k2 + w.kc);
    for (Real d : ramp(ds, dMin, 20000)) pos.push_back(Vector3r(0.1 - a + d, 0.02, 0.03));
    const LawRecord r = t.drive(pos, {}, {});
    EXPECT_EQ(r.normal.back(), Vector3r(-1, 0, 0));
    // Paper eq. 2 with kc_wall: f_c,max = -kc_wall k2 δf / (kc_wall + k2).
    EXPECT_NEAR(r.fn.back(), -w.kc * m.k2 * df / (w.kc + m.k2), 1e-12);
}

TEST(Walls, WallFrictionIsTheWalls) {
    HealMat m;
    m.gamma_n = m.gamma_t = 0;
    for (Real mu : {0.0, 0.3}) {
        Wall w;  // z- wall at z = 0
        w.mu = mu;
        LawTester t(m, w, 0.005, 5e-6);
        std::vector<Vector3r> pos;
        for (int k = 0; k <= 100; ++k) pos.push_back(Vector3r(0, 0, 0.005 - 1e-4 * k / 100));
        for (int k = 1; k <= 200; ++k) pos.push_back(Vector3r(1e-4 * k, 0, 0.005 - 1e-4));  // slide along x
        const LawRecord r = t.drive(pos, {}, {});
        const Real fn = m.k1 * 1e-4;
        EXPECT_NEAR(r.ft.back().norm(), mu * fn, 1e-12);
        if (mu > 0) { EXPECT_LT(r.ft.back().x(), 0); }
    }
}

TEST(Walls, MovingWallVelocityEntersTheContact) {
    HealMat m;
    m.gamma_n = 1e-3;
    Wall w;  // z- wall moving up into a sphere at rest: δ̇ = wall speed
    w.velocity = 0.2;
    LawTester t(m, w, 0.005, 5e-6);
    std::vector<Vector3r> pos(50, Vector3r(0, 0, 0.005 - 1e-6));
    const LawRecord r = t.drive(pos, {}, {});
    EXPECT_NEAR(r.deltaDot[0], 0.2, 1e-15);
    EXPECT_NEAR(r.fn[0] - r.fHys[0], 1e-3 * 0.2, 1e-15);
    EXPECT_NEAR(r.delta[10], 1e-6 + 10 * 0.2 * 5e-6, 1e-15);
}

// Tangential force of Luding's law (MODEL.md "Tangential force"): spring in the tangent plane,
// Coulomb limit μ max(0, f_n + k'c δ) with the adhesion shift, slip reset of ξ.
#include <gtest/gtest.h>

#include <Eigen/Geometry>  // AngleAxis
#include <cmath>

#include "LawHarness.hpp"

using namespace healdem;
using healdem::test::LawHarness;

namespace {
// A contact on the virgin branch at overlap d with no tangential viscosity (unless asked).
LawHarness loaded(Real d, Real gammaT = 0) {
    HealMat m;
    m.gamma_t = gammaT;
    m.gamma_n = 0;
    LawHarness c(m);
    c.at(d);
    return c;
}
}  // namespace

TEST(TangentialForce, SticksBelowTheCoulombLimit) {
    LawHarness c = loaded(1e-4);
    const Real fn = c.mat.k1 * 1e-4, limit = c.mat.mu * (fn + c.kc * 1e-4);
    const Vector3r v(2, 0, 0);  // mm/µs; per step ξ grows by v dt
    for (int k = 1; k <= 20; ++k) {
        const LudingForce f = c.at(1e-4, 0, v);
        const Vector3r u = v * c.dt * k;
        EXPECT_FALSE(f.slip);
        EXPECT_NEAR((f.ft + c.mat.kt * u).norm(), 0, 1e-15);
        EXPECT_LT(f.ft.norm(), limit);
    }
}

TEST(TangentialForce, TangentialViscosityAddsToTheTrialForce) {
    LawHarness c = loaded(1e-4, 1e-5);
    const Vector3r v(0, 3, 0);
    const LudingForce f = c.at(1e-4, 0, v);
    EXPECT_NEAR((f.ft - (-c.mat.kt * v * c.dt - 1e-5 * v)).norm(), 0, 1e-16);
}

TEST(TangentialForce, SlipsAtTheShiftedCoulombLimitAndResetsTheSpring) {
    for (Real gammaT : {0.0, 1e-5}) {
        LawHarness c = loaded(1e-4, gammaT);
        const Real fn = c.mat.k1 * 1e-4, limit = c.mat.mu * (fn + c.kc * 1e-4);
        const Vector3r v(40, -30, 0);  // fast: slips within a few steps
        bool slipped = false;
        for (int k = 0; k < 200; ++k) {
            const LudingForce f = c.at(1e-4, 0, v);
            EXPECT_LE(f.ft.norm(), limit * (1 + 1e-14));
            if (f.slip) {
                slipped = true;
                EXPECT_NEAR(f.ft.norm(), limit, 1e-14 * limit);
                EXPECT_NEAR((f.ft.normalized() + v.normalized()).norm(), 0, 1e-12);  // opposes sliding
                // The spring holds exactly the elastic share of the sliding force.
                EXPECT_NEAR((-c.mat.kt * c.hist.xi - gammaT * v - f.ft).norm(), 0, 1e-15);
            }
        }
        EXPECT_TRUE(slipped);
    }
}

TEST(TangentialForce, AdhesionShiftAllowsFrictionUnderTension) {
    // On the unloading line f_n < 0 but f_n + k'c δ > 0: the contact still sticks.
    LawHarness c = loaded(0.8 * 5e-4);
    LudingForce f;
    Real d = 0.8 * 5e-4;
    while (true) {
        d *= 0.999;
        f = c.at(d);
        if (f.fn < 0) break;
    }
    ASSERT_EQ(f.branch, Branch::Unloading);
    ASSERT_GT(f.fn + c.kc * d, 0);
    f = c.at(d, 0, Vector3r(1e-3, 0, 0));
    EXPECT_FALSE(f.slip);
    EXPECT_GT(f.ft.norm(), 0);
    EXPECT_LE(f.ft.norm(), c.mat.mu * (f.fn + c.kc * d));
}

TEST(TangentialForce, LimitIsZeroOnTheAdhesiveBranch) {
    LawHarness c = loaded(0.8 * 5e-4);
    Real d = 0.8 * 5e-4;
    LudingForce f;
    do {
        d *= 0.99;
        f = c.at(d);
    } while (f.branch != Branch::Adhesive);
    f = c.at(d * 0.999, 0, Vector3r(1e-3, 2e-3, 0));
    ASSERT_EQ(f.branch, Branch::Adhesive);
    EXPECT_EQ(f.ft.norm(), 0);
    EXPECT_TRUE(f.slip);
    EXPECT_EQ(c.hist.xi.norm(), 0);  // no tangential viscosity: the spring is emptied
}

TEST(TangentialForce, SpringStaysInTheTangentPlaneWithItsLength) {
    LawHarness c = loaded(1e-4);
    c.at(1e-4, 0, Vector3r(1.5, -0.5, 0));
    const Real len = c.hist.xi.norm();
    ASSERT_GT(len, 0);
    // Rotate the normal step by step about an axis inclined to both n and ξ, as a rigid rotation
    // of the pair would (no relative sliding: v_t = 0).
    const Vector3r axis = Vector3r(0.3, 1, 0.2).normalized();
    for (int k = 1; k <= 400; ++k) {
        const Real angle = 0.02 * k;
        c.geom.normal = Eigen::AngleAxis<Real>(angle, axis) * Vector3r(0, 0, 1);
        const LudingForce f = c.at(1e-4);
        EXPECT_NEAR(c.hist.xi.norm(), len, 1e-14 * len);
        EXPECT_NEAR(c.hist.xi.dot(c.geom.normal), 0, 1e-14 * len);
        EXPECT_NEAR(f.ft.norm(), c.mat.kt * len, 1e-14 * c.mat.kt * len);
    }
}

TEST(TangentialForce, SpringKeepsItsLengthOverManySmallTurns) {
    // Per-step turns of 1e-4 rad (ε = 1e-8: the series branch of the rescale) and of 0.05 rad
    // (ε ~ 2.5e-3: the square-root branch): after 2000 steps the length is still exact.
    for (Real dAngle : {1e-4, 0.05}) {
        LawHarness c = loaded(1e-4);
        c.at(1e-4, 0, Vector3r(1.5, -0.5, 0));
        const Real len = c.hist.xi.norm();
        const Vector3r axis = Vector3r(1, 0.4, 0).normalized();
        for (int k = 1; k <= 2000; ++k) {
            c.geom.normal = Eigen::AngleAxis<Real>(dAngle * k, axis) * Vector3r(0, 0, 1);
            c.at(1e-4);
            ASSERT_NEAR(c.hist.xi.dot(c.geom.normal), 0, 1e-15 * len);
        }
        EXPECT_NEAR(c.hist.xi.norm(), len, 1e-13 * len) << "turn per step " << dAngle;
    }
}

TEST(TangentialForce, ZeroStiffnessSlipKeepsNoSpring) {
    HealMat m;
    m.kt = 0;
    m.gamma_t = 1e-3;
    m.gamma_n = 0;
    LawHarness c(m);
    c.at(1e-4);
    const LudingForce f = c.at(1e-4, 0, Vector3r(1e3, 0, 0));  // viscous force far over the limit
    EXPECT_TRUE(f.slip);
    EXPECT_EQ(c.hist.xi.norm(), 0);
    EXPECT_NEAR(f.ft.norm(), m.mu * (m.k1 * 1e-4 + m.kc * 1e-4), 1e-16);
}

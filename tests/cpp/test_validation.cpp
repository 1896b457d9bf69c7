// Every invalid parameter is refused with a message naming it, its value and the valid range.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/Wall.hpp"
#include "dem/HealMat.hpp"
#include "dem/LawTester.hpp"

using namespace healdem;

namespace {
const Real kNaN = std::numeric_limits<Real>::quiet_NaN();
const Real kInf = std::numeric_limits<Real>::infinity();

void expectRefused(const std::function<void()>& f, const std::string& name, const std::string& value) {
    try {
        f();
        ADD_FAILURE() << name << " = " << value << " was accepted";
    } catch (const std::invalid_argument& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find(name), std::string::npos) << msg;
        EXPECT_NE(msg.find(value), std::string::npos) << msg;
        EXPECT_NE(msg.find("must be"), std::string::npos) << msg;
    }
}

struct Case {
    const char* name;
    Real HealMat::*field;
    std::vector<Real> bad;
    const char* shown;  // how the first bad value appears in the message
};
}  // namespace

TEST(Validation, EveryInvalidMaterialParameterIsRefused) {
    const std::vector<Case> cases = {
        {"density", &HealMat::density, {0, -1, kNaN, kInf}, "0"},
        {"k1", &HealMat::k1, {0, -1, 5, 6, kNaN, kInf}, "0"},
        {"k2", &HealMat::k2, {0, -1, kNaN, kInf}, "0"},
        {"kc", &HealMat::kc, {-1e-9, kNaN, kInf}, "-1e-09"},
        {"kt", &HealMat::kt, {-1, kNaN, kInf}, "-1"},
        {"mu", &HealMat::mu, {-0.1, kNaN, kInf}, "-0.1"},
        {"gamma_n", &HealMat::gamma_n, {-1, kNaN, kInf}, "-1"},
        {"gamma_t", &HealMat::gamma_t, {-1, kNaN, kInf}, "-1"},
        {"phi_f", &HealMat::phi_f, {0, 1, -0.1, 1.5, kNaN, kInf}, "0"},
    };
    for (const Case& c : cases) {
        for (Real v : c.bad) {
            HealMat m;
            m.*c.field = v;
            std::ostringstream shown;
            shown.precision(6);  // messages print six significant digits
            shown << v;
            // k2 <= k1 is reported on k1, the parameter whose range it bounds.
            const std::string name = (c.field == &HealMat::k2 && v > 0 && std::isfinite(v)) ? "k1" : c.name;
            expectRefused([&] { m.validate(); }, name, shown.str());
        }
    }
    HealMat m;
    m.k2 = 2;  // below the default k1 = 2.5
    expectRefused([&] { m.validate(); }, "k1", "2.5");
    HealMat().validate();  // the paper's defaults are valid
}

TEST(Validation, InvalidWallsAreRefused) {
    auto refuse = [](std::function<void(Wall&)> edit, const std::string& name, const std::string& value) {
        Wall w;
        edit(w);
        expectRefused([&] { w.validate(); }, name, value);
    };
    refuse([](Wall& w) { w.axis = 3; }, "Wall.axis", "3");
    refuse([](Wall& w) { w.side = 0; }, "Wall.side", "0");
    refuse([](Wall& w) { w.mu = -1; }, "Wall z- mu", "-1");
    refuse([](Wall& w) { w.kc = kNaN; }, "Wall z- kc", "nan");
    refuse([](Wall& w) { w.position = kInf; }, "Wall z- position", "inf");
    refuse([](Wall& w) { w.velocity = kNaN; }, "Wall z- velocity", "nan");
}

TEST(Validation, LawTesterRefusesBadInput) {
    HealMat m;
    expectRefused([&] { LawTester(m, m, 0, 0.005, 5e-6); }, "radius_i", "0");
    expectRefused([&] { LawTester(m, m, 0.005, -1, 5e-6); }, "radius_j", "-1");
    expectRefused([&] { LawTester(m, m, 0.005, 0.005, 0); }, "dt", "0");
    expectRefused([&] { LawTester(m, m, 0.005, 0.005, kNaN); }, "dt", "nan");
    HealMat bad;
    bad.k1 = 7;
    expectRefused([&] { LawTester(m, bad, 0.005, 0.005, 5e-6); }, "k1", "7");
    LawTester t(m, m, 0.005, 0.005, 5e-6);
    expectRefused([&] { t.setKcI(-2); }, "kc_i", "-2");
    expectRefused([&] { t.drive({Vector3r(0, 0, kNaN)}, {}, {}); }, "relative position row 0[2]", "nan");
    expectRefused([&] { t.collide(Vector3r(0, 0, -1), Vector3r::Zero(), Vector3r::Zero(), -1, 10); }, "gap", "-1");
    EXPECT_THROW(t.drive({}, {}, {}), std::invalid_argument);
    EXPECT_THROW(t.drive({Vector3r::Zero()}, {}, {}), std::invalid_argument);  // coincident centres
    EXPECT_THROW(t.drive({Vector3r(0, 0, 0.01)}, {Vector3r::Zero(), Vector3r::Zero()}, {}), std::invalid_argument);
    EXPECT_THROW(t.wall(), std::invalid_argument);
}

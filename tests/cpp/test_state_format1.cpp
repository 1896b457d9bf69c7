// Format 1 state files (before the field tables) load by their frozen layout (FieldState.hpp
// kFormat1), not by today's field lists: a class that has gained fields, in any order, still reads
// them, the new fields keeping their defaults.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>

#include "core/FieldState.hpp"
#include "core/Hash.hpp"
#include "core/StateFile.hpp"

using namespace healdem;

namespace {
// BackgroundDamping's two fields of format 1 in another order, with one added before them.
#define GROWN_DAMPING_FIELDS(F)                                                              \
    F(Real, extra, 7.0, "-", valid::atLeast(0), Param, "a field added after format 1")       \
    F(Real, gammaBr, 5e-5, "mg/µs", valid::atLeast(0), Param, "rotational viscosity")        \
    F(Real, gammaB, 2e-4, "mg/µs", valid::atLeast(0), Param, "translational viscosity")
struct GrownDamping {
    HEALDEM_FIELDS(GrownDamping, GROWN_DAMPING_FIELDS)
};

// A material as format 1 stored it (9 reals), and a class with a field added in the middle.
#define GROWN_MAT_FIELDS(F)                                                                  \
    F(Real, density, 2.0, "mg/mm³", valid::above(0), Param, "")                           \
    F(Real, k1, 2.5, "mg/µs²", valid::above(0), Param, "")                                 \
    F(Real, added, -1.0, "-", valid::any(), Param, "a field added after format 1")           \
    F(Real, k2, 5.0, "mg/µs²", valid::above(0), Param, "")                                 \
    F(Real, kc, 0.0, "mg/µs²", valid::atLeast(0), Param, "")                                 \
    F(Real, kt, 1.0, "mg/µs²", valid::atLeast(0), Param, "")                                 \
    F(Real, mu, 1.0, "-", valid::atLeast(0), Param, "")                                      \
    F(Real, gamma_n, 5e-5, "mg/µs", valid::atLeast(0), Param, "")                            \
    F(Real, gamma_t, 1e-5, "mg/µs", valid::atLeast(0), Param, "")                            \
    F(Real, phi_f, 0.05, "-", valid::atLeast(0), Param, "")
struct GrownMat {
    HEALDEM_FIELDS(GrownMat, GROWN_MAT_FIELDS)
};

// `w`'s fields in a file of format version 1: the writer's file with its version and checksum
// rewritten (doc/state-format.md: magic, u32 version, u64 body size, body, u64 FNV-1a).
std::string writeFormat1(const StateWriter& w) {
    const std::string path = ::testing::TempDir() + "format1.hdem";
    w.writeFile(path);
    std::ifstream in(path, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::uint32_t one = 1;
    std::memcpy(&bytes[8], &one, 4);
    const std::uint64_t h = fnv1a(bytes.data(), bytes.size() - 8);
    std::memcpy(&bytes[bytes.size() - 8], &h, 8);
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
    return path;
}
}  // namespace

TEST(StateFormat1, EngineFieldsLoadByTheFrozenLayoutWhateverTheClassHoldsNow) {
    StateWriter w;
    w.real("background_damping.gamma_b", 3e-4);
    w.real("background_damping.gamma_br", 6e-5);
    StateReader r(writeFormat1(w));
    ASSERT_EQ(r.version(), 1u);
    GrownDamping d;
    loadFields(r, "background_damping", d);
    EXPECT_EQ(d.gammaB, 3e-4);
    EXPECT_EQ(d.gammaBr, 6e-5);
    EXPECT_EQ(d.extra, 7.0);  // its default
    r.expectEnd();
}

TEST(StateFormat1, AMaterialArrayLoadsByTheFrozenOrder) {
    StateWriter w;
    const Real v[9] = {2.2, 2.0, 4.5, 0.7, 0.8, 0.4, 4e-5, 2e-5, 0.06};  // density k1 k2 kc kt mu γn γt φf
    w.reals("material", v, 9);
    StateReader r(writeFormat1(w));
    GrownMat m;
    loadFieldsPositional(r, "material", m);
    EXPECT_EQ(m.density, 2.2);
    EXPECT_EQ(m.k1, 2.0);
    EXPECT_EQ(m.k2, 4.5);
    EXPECT_EQ(m.kc, 0.7);
    EXPECT_EQ(m.mu, 0.4);
    EXPECT_EQ(m.phi_f, 0.06);
    EXPECT_EQ(m.added, -1.0);
}

// An axis-aligned planar wall: one face of the sample box. The wall on the minus side of an
// axis ("x-") pushes towards +axis, the one on the plus side ("x+") towards -axis.
// A wall contact treats the wall as a sphere of infinite radius (MODEL.md "Contact geometry").
//
// Each wall is, at any time, fixed, pressure-controlled (a massive wall pushed inward by p(t) A
// against its contact forces) or in prescribed motion (position x(t)); WallController moves it.
#pragma once
#include <string>

#include "Fields.hpp"
#include "Math.hpp"
#include "Schedule.hpp"

namespace healdem {

enum class WallMode : int { Fixed = 0, Pressure = 1, Motion = 2 };

#define WALL_FIELDS(F)                                                                                 \
    F(int, axis, 2, "", valid::oneOf(0, 2, " (x, y, z)"), Init, "the axis the wall is normal to")       \
    F(int, side, -1, "", valid::sign(" (-1: the minus wall, pushing towards +axis)"), Init,             \
      "which wall of the axis")                                                                          \
    F(Real, position, 0, "mm", valid::finite(), Param, "plane coordinate along the axis")                \
    F(Real, velocity, 0, "mm/µs", valid::finite(), Param, "plane velocity along the axis")               \
    F(Real, mu, 0, "", valid::atLeast(0), Param, "wall friction coefficient μ_wall")                     \
    F(Real, kc, 0, "mg/µs²", valid::atLeast(0), Param, "wall adhesion kc_wall, used unmixed as the contact's k'c") \
    F(WallMode, mode, WallMode::Fixed, "", valid::oneOf(0, 2, " (fixed, pressure, motion)"), ReadOnly,   \
      "FIXED, PRESSURE or MOTION (set by fix, set_pressure, set_motion)")                               \
    F(Real, mass, 0, "mg", valid::atLeast(0, " (0: one layer of particles, set when a run starts)"), ReadOnly, \
      "pressure mode: the wall's mass")                                                                  \
    F(Real, loadPosition, 0, "mm", valid::any(), State, "the position at which load was computed")      \
    F(Real, load, 0, "1e3 N", valid::any(), State, "force of its contacts pushing it out, last step")   \
    F(Real, area, 0, "mm²", valid::any(), State, "face area, last step")                                \
    F(int, contacts, 0, "", valid::any(), State, "number of particles touching it, last step")

struct Wall {
    // The measured fields (State) are set by the interaction loop every step: load = Σ f_n over
    // the wall's contacts at loadPosition (before the wall moved); area = the product of the other
    // two box edges.
    HEALDEM_FIELDS(Wall, WALL_FIELDS)
    Schedule pressure;     // pressure mode: p(t) [1e9 Pa], pushing the wall into the sample
    Schedule motion;       // motion mode: position x(t) [mm]

    // Unit normal pointing into the sample (from the wall to a particle touching it), and a
    // velocity relative to the wall (which moves along its axis). Both built component by
    // component: an indexed store (n[axis] = ...) sends the vector through memory, and reading
    // it back whole stalls on that narrow store (store forwarding: 40 % of the wall contacts'
    // time, doc/benchmarks/log.md 2026-12-22).
    Vector3r inwardNormal() const {
        const Real s = inwardSign();
        return Vector3r(axis == 0 ? s : 0, axis == 1 ? s : 0, axis == 2 ? s : 0);
    }
    Vector3r relativeVelocity(const Vector3r& v) const {
        return Vector3r(axis == 0 ? v[0] - velocity : v[0], axis == 1 ? v[1] - velocity : v[1],
                        axis == 2 ? v[2] - velocity : v[2]);
    }
    Real inwardSign() const { return side < 0 ? 1 : -1; }
    std::string name() const { return std::string(1, "xyz"[axis]) + (side < 0 ? "-" : "+"); }
    Real stress() const { return area > 0 ? load / area : 0; }  // compressive positive [1e9 Pa]

    // Throws std::invalid_argument naming the first invalid attribute.
    void validate() const;
};

// "x-" -> (0, -1) ...; throws std::invalid_argument listing the valid names.
void parseWallName(const std::string& name, int& axis, int& side);

}  // namespace healdem

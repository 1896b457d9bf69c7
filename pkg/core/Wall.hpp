// An axis-aligned planar wall: one face of the sample box. The wall on the minus side of an
// axis ("x-") pushes towards +axis, the one on the plus side ("x+") towards -axis.
// A wall contact treats the wall as a sphere of infinite radius (MODEL.md "Contact geometry").
//
// Each wall is, at any time, fixed, pressure-controlled (a massive wall pushed inward by p(t) A
// against its contact forces) or in prescribed motion (position x(t)); WallController moves it.
#pragma once
#include <string>

#include "Math.hpp"
#include "Schedule.hpp"

namespace healdem {

enum class WallMode : int { Fixed = 0, Pressure = 1, Motion = 2 };

struct Wall {
    int axis = 2;          // 0, 1, 2 for x, y, z
    int side = -1;         // -1: the "minus" wall (inward normal +axis), +1: the "plus" wall
    Real position = 0;     // coordinate of the plane along `axis` [mm]
    Real velocity = 0;     // velocity of the plane along `axis` [mm/µs]
    Real mu = 0;           // wall friction coefficient μ_wall [-]
    Real kc = 0;           // wall adhesion stiffness kc_wall, used unmixed as the contact's k'c [mg/µs²]

    WallMode mode = WallMode::Fixed;
    Real mass = 0;         // pressure mode [mg]; 0: the default, set when a run starts (doc/engine.md)
    Schedule pressure;     // pressure mode: p(t) [1e9 Pa], pushing the wall into the sample
    Schedule motion;       // motion mode: position x(t) [mm]

    // Measured by the interaction loop every step.
    Real loadPosition = 0; // the position at which `load` was computed (before the wall moved) [mm]
    Real load = 0;         // Σ f_n over the wall's contacts: the force pushing it outward [1e3 N]
    Real area = 0;         // current face area, the product of the other two box edges [mm²]
    int contacts = 0;      // number of touching particles

    // Unit normal pointing into the sample (from the wall to a particle touching it).
    Vector3r inwardNormal() const {
        Vector3r n = Vector3r::Zero();
        n[axis] = side < 0 ? 1 : -1;
        return n;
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

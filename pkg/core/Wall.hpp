// An axis-aligned planar wall: one face of the sample box. The wall on the minus side of an
// axis ("x-") pushes towards +axis, the one on the plus side ("x+") towards -axis.
// A wall contact treats the wall as a sphere of infinite radius (MODEL.md "Contact geometry").
#pragma once
#include <string>

#include "Math.hpp"

namespace healdem {

struct Wall {
    int axis = 2;          // 0, 1, 2 for x, y, z
    int side = -1;         // -1: the "minus" wall (inward normal +axis), +1: the "plus" wall
    Real position = 0;     // coordinate of the plane along `axis` [mm]
    Real velocity = 0;     // velocity of the plane along `axis` [mm/µs]
    Real mu = 0;           // wall friction coefficient μ_wall [-]
    Real kc = 0;           // wall adhesion stiffness kc_wall, used unmixed as the contact's k'c [mg/µs²]

    // Unit normal pointing into the sample (from the wall to a particle touching it).
    Vector3r inwardNormal() const {
        Vector3r n = Vector3r::Zero();
        n[axis] = side < 0 ? 1 : -1;
        return n;
    }
    std::string name() const { return std::string(1, "xyz"[axis]) + (side < 0 ? "-" : "+"); }

    // Throws std::invalid_argument naming the first invalid attribute.
    void validate() const;
};

}  // namespace healdem

// ScGeom: the geometry of one sphere contact, as YADE's Ig2 functors produce it, and the two
// Ig2 functors healdem needs. Notation of MODEL.md "Contact geometry": particle i, partner j
// (a sphere or a wall), n from j to i. The contact size a12, which only the constants δf and δ*
// depend on, is Ip2's business (contactSize in Ip2_HealMat_HealMat_HealPhys.hpp).
#pragma once
#include <cmath>

#include "../core/Math.hpp"
#include "../core/Wall.hpp"

namespace healdem {

struct ScGeom {
    Real delta;        // overlap δ [mm]; the pair touches only while δ > 0
    Vector3r normal;   // unit normal n, from j to i
    Real armI, armJ;   // contact arms a'_i = a_i - δ/2, a'_j (0 for a wall) [mm]
    Real deltaDot;     // δ̇ = -n·v_ij, positive while approaching [mm/µs]
    Vector3r vt;       // tangential relative surface velocity v_t [mm/µs]
};

// Relative surface velocity split into δ̇ and v_t (Herbst & Luding 2008 eqs. 3-4).
HEALDEM_INLINE void setRelativeVelocity(ScGeom& g, const Vector3r& vij) {
    const Real vn = g.normal.dot(vij);
    g.deltaDot = -vn;
    g.vt = vij - vn * g.normal;
}

struct Ig2_Sphere_Sphere_ScGeom {
    // rij = r_i - r_j (the caller applies any periodic shift). Returns false if |rij| = 0.
    // velocity: compute δ̇ and v_t (a scene without any viscosity or friction needs neither);
    // spin: include the spins in v_ij (only a scene with friction has them).
    template <bool velocity = true, bool spin = true>
    HEALDEM_INLINE static bool go(const Vector3r& rij, Real ai, Real aj, const Vector3r& vi, const Vector3r& vj,
                   const Vector3r& wi, const Vector3r& wj, ScGeom& g) {
        const Real dist = rij.norm();
        if (!(dist > 0)) return false;
        g.delta = ai + aj - dist;  // Herbst & Luding 2008 eq. 1
        g.normal = rij * (1 / dist);  // one division, not three
        g.armI = ai - g.delta / 2;
        g.armJ = aj - g.delta / 2;
        if (velocity) {
            Vector3r vij = vi - vj;
            if (spin) vij += cross(g.normal, g.armI * wi + g.armJ * wj);  // a'_i n×ω_i + a'_j n×ω_j
            setRelativeVelocity(g, vij);
        }
        return true;
    }
};

struct Ig2_Wall_Sphere_ScGeom {
    // The wall is a sphere of infinite radius: no arm and no rotation on its side.
    template <bool velocity = true, bool spin = true>
    HEALDEM_INLINE static void go(const Wall& w, const Vector3r& ri, Real ai, const Vector3r& vi,
                   const Vector3r& wi, ScGeom& g) {
        g.normal = w.inwardNormal();
        g.delta = ai - (ri[w.axis] - w.position) * w.inwardSign();
        g.armI = ai - g.delta / 2;
        g.armJ = 0;
        if (velocity) {
            Vector3r vij = vi;
            if (spin) vij += g.armI * cross(g.normal, wi);
            setRelativeVelocity(g, w.relativeVelocity(vij));
        }
    }
};

}  // namespace healdem

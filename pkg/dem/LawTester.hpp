// LawTester: two bodies (two spheres, or a sphere and a wall) driven along a prescribed relative
// motion, or left to collide freely, through the production Ig2 -> Ip2 -> Law2 chain and the
// production integrator (compare Woo's LawTester). Used by the law's tests and its figures.
//
// Particle i is a sphere; its partner j is a second sphere or a Wall. The tester keeps its state
// between calls, so a path can be continued after changing a particle's kc ("live" adhesion).
#pragma once
#include <optional>
#include <vector>

#include "../core/Wall.hpp"
#include "HealMat.hpp"
#include "HealPhys.hpp"
#include "Law2_ScGeom_HealPhys_Luding.hpp"
#include "ScGeom.hpp"

namespace healdem {

// One row per step; vectors are in the tester's frame.
struct LawRecord {
    std::vector<Real> t, delta, deltaDot, fHys, fn, deltaMax;
    std::vector<Vector3r> normal, ft, xi, relPos, relVel;
    std::vector<int> branch, slip;
    void append(Real time, const ScGeom& g, const LudingForce& f, const HealHistory& h,
                const Vector3r& rel, const Vector3r& vel);
    std::size_t size() const { return t.size(); }
};

class LawTester {
public:
    LawTester(const HealMat& mi, const HealMat& mj, Real radiusI, Real radiusJ, Real dt);
    LawTester(const HealMat& mi, const Wall& wall, Real radiusI, Real dt);

    // Prescribed motion: step k places i at relPos[k] relative to j (for a wall: i's absolute
    // position, the wall moving with its own velocity), with i's relative velocity the backward
    // difference (relPos[k] - relPos[k-1]) / dt (zero on the very first step of the tester) and
    // spins omegaI[k], omegaJ[k] (empty: zero). Nothing is integrated.
    LawRecord drive(const std::vector<Vector3r>& relPos, const std::vector<Vector3r>& omegaI,
                    const std::vector<Vector3r>& omegaJ);

    // Free motion: i starts at gap + a_i + a_j (or gap + a_i from the wall) along the normal axis
    // with relative velocity vRel (relative to the wall's velocity for a wall) and spins omegaI, omegaJ, and both bodies move under the contact
    // forces alone (the wall with its prescribed velocity) until they separate after touching,
    // or maxSteps. The run continues the tester's clock but restarts its bodies and history.
    LawRecord collide(const Vector3r& vRel, const Vector3r& omegaI, const Vector3r& omegaJ, Real gap,
                      long maxSteps);

    void reset();  // back to no contact, zero time, no history

    // Live adhesion: setting a particle's kc changes k'c of the existing contact at the next step
    // and touches neither δmax nor ξ.
    Real kcI() const { return kcI_; }
    Real kcJ() const { return kcJ_; }
    void setKcI(Real kc);
    void setKcJ(Real kc);

    bool hasWall() const { return wall_.has_value(); }
    Wall& wall();
    const HealPhys& phys() const { return phys_; }
    const HealHistory& history() const { return history_; }
    bool touching() const { return touching_; }
    Real time() const { return time_; }
    Real dt() const { return dt_; }
    Real radiusI() const { return aI_; }
    Real radiusJ() const { return aJ_; }  // 0 for a wall
    Real massI() const { return massI_; }
    Real massJ() const { return massJ_; }  // 0 for a wall (infinite mass)
    Real contactKc() const;                // the k'c the law uses now
    Vector3r relativeVelocity() const;  // of the centres, v_i - v_j or v_i - v_wall (half step)
    Vector3r relativePosition() const;                       // r_i - r_j, or r_i for a wall
    Vector3r omegaI() const { return wI_; }
    Vector3r omegaJ() const { return wJ_; }

private:
    void init(Real dt);
    void checkDt() const;  // refuses a dt above the leapfrog stability bound of this pair
    // Geometry, force and record for the current state; returns the force on i.
    LudingForce step(LawRecord& rec, ScGeom& g);

    HealMat matI_, matJ_;
    std::optional<Wall> wall_;
    Real aI_, aJ_ = 0, dt_, massI_, massJ_ = 0, inertiaI_, inertiaJ_ = 0;
    Real kcI_, kcJ_ = 0;
    HealPhys phys_;
    HealHistory history_;
    bool touching_ = false, started_ = false;
    Real time_ = 0;
    Vector3r xI_, xJ_, vI_, vJ_, wI_, wJ_;
};

}  // namespace healdem

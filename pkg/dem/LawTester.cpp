#include "LawTester.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "../common/Leapfrog.hpp"
#include "../core/Validate.hpp"
#include "Ip2_HealMat_HealMat_HealPhys.hpp"
#include "../core/TimeStep.hpp"

namespace healdem {

namespace {
Real sphereMass(const HealMat& m, Real a) { return m.density * sphereVolume(a); }
}  // namespace

void LawRecord::append(Real time, const ScGeom& g, const LudingForce& f, const HealHistory& h,
                       const Vector3r& rel, const Vector3r& vel) {
    t.push_back(time);
    delta.push_back(g.delta);
    deltaDot.push_back(g.deltaDot);
    fHys.push_back(f.fHys);
    fn.push_back(f.fn);
    deltaMax.push_back(h.deltaMax);
    normal.push_back(g.normal);
    ft.push_back(f.ft);
    xi.push_back(h.xi);
    relPos.push_back(rel);
    relVel.push_back(vel);
    branch.push_back(static_cast<int>(f.branch));
    slip.push_back(f.slip ? 1 : 0);
}

LawTester::LawTester(const HealMat& mi, const HealMat& mj, Real radiusI, Real radiusJ, Real dt)
    : matI_(mi), matJ_(mj), aI_(radiusI), aJ_(radiusJ) {
    mi.validate();
    mj.validate();
    requirePositive("radius_i", radiusI, "mm");
    requirePositive("radius_j", radiusJ, "mm");
    massJ_ = sphereMass(mj, aJ_);
    inertiaJ_ = Real(0.4) * massJ_ * aJ_ * aJ_;
    kcJ_ = mj.kc;
    init(dt);
}

LawTester::LawTester(const HealMat& mi, const Wall& wall, Real radiusI, Real dt)
    : matI_(mi), matJ_(mi), wall_(wall), aI_(radiusI) {
    mi.validate();
    wall.validate();
    requirePositive("radius_i", radiusI, "mm");
    init(dt);
}

void LawTester::init(Real dt) {
    requirePositive("dt", dt, "µs");
    dt_ = dt;
    massI_ = sphereMass(matI_, aI_);
    inertiaI_ = Real(0.4) * massI_ * aI_ * aI_;  // I = 2/5 m a²
    kcI_ = matI_.kc;
    phys_ = wall_ ? Ip2_HealMat_Wall_HealPhys::go(matI_, *wall_, wallContactSize(aI_))
                  : Ip2_HealMat_HealMat_HealPhys::go(matI_, matJ_, contactSize(aI_, aJ_));
    checkDt();
    reset();
}

void LawTester::reset() {
    history_ = HealHistory();
    touching_ = started_ = false;
    time_ = 0;
    xI_ = xJ_ = vI_ = vJ_ = wI_ = wJ_ = Vector3r::Zero();
}

void LawTester::setKcI(Real kc) {
    requireNonNegative("kc_i", kc, "mg/µs²");
    kcI_ = kc;
}

void LawTester::setKcJ(Real kc) {
    if (hasWall()) throw std::invalid_argument("kc_j: the partner is a wall; set wall.kc instead");
    requireNonNegative("kc_j", kc, "mg/µs²");
    kcJ_ = kc;
}

Wall& LawTester::wall() {
    if (!wall_) throw std::invalid_argument("wall: this LawTester holds two spheres, not a wall");
    return *wall_;
}

Real LawTester::contactKc() const { return wall_ ? wall_->kc : healdem::contactKc(kcI_, kcJ_); }

Vector3r LawTester::relativePosition() const { return wall_ ? xI_ : Vector3r(xI_ - xJ_); }

Vector3r LawTester::relativeVelocity() const {
    const Vector3r v = vI_ - vJ_;
    return wall_ ? wall_->relativeVelocity(v) : v;
}

void LawTester::checkDt() const {
    const Real m12 = wall_ ? massI_ : massI_ * massJ_ / (massI_ + massJ_);
    const Real gn = std::max(matI_.gamma_n, matJ_.gamma_n);
    using Kind = Oscillator::Kind;
    const TimeStepInfo info =
        estimateTimeStep({{"k2", Kind::Normal, std::max(matI_.k2, matJ_.k2), m12, gn},
                          {"the contact's kc (adhesive branch)", Kind::Adhesive, contactKc(), m12, 0},
                          {"kt with rotation", Kind::Tangential, std::max(matI_.kt, matJ_.kt), m12 * 2 / 7,
                           std::max(matI_.gamma_t, matJ_.gamma_t)}});
    checkTimeStep(dt_, info, false, {});
}

LudingForce LawTester::step(LawRecord& rec, ScGeom& g) {
    if (wall_) {
        wall_->validate();  // the user may have edited it through wall()
        Ig2_Wall_Sphere_ScGeom::go(*wall_, xI_, aI_, vI_, wI_, g);
    } else if (!Ig2_Sphere_Sphere_ScGeom::go(xI_ - xJ_, aI_, aJ_, vI_, vJ_, wI_, wJ_, g)) {
        throw std::invalid_argument("relative position = (0, 0, 0) is invalid: the sphere centres coincide");
    }
    // Constants from the Ip2 functor every step, as the interaction loop does: a wall's μ (like
    // its kc) acts on existing contacts as soon as it is changed.
    phys_ = wall_ ? Ip2_HealMat_Wall_HealPhys::go(matI_, *wall_, wallContactSize(aI_))
                  : Ip2_HealMat_HealMat_HealPhys::go(matI_, matJ_, contactSize(aI_, aJ_));
    LudingForce f;
    touching_ = Law2_ScGeom_HealPhys_Luding::go(g, phys_, contactKc(), dt_, history_, f);
    rec.append(time_, g, f, history_, relativePosition(), relativeVelocity());
    return f;
}

LawRecord LawTester::drive(const std::vector<Vector3r>& relPos, const std::vector<Vector3r>& omegaI,
                           const std::vector<Vector3r>& omegaJ) {
    if (relPos.empty()) throw std::invalid_argument("relative positions: got 0 steps, need at least 1");
    auto checkSpins = [&](const std::vector<Vector3r>& w, const char* name) {
        if (!w.empty() && w.size() != relPos.size())
            throw std::invalid_argument(std::string(name) + ": got " + std::to_string(w.size()) +
                                        " rows, need 0 or one per step (" +
                                        std::to_string(relPos.size()) + ")");
        for (std::size_t k = 0; k < w.size(); ++k)
            if (!isFinite(w[k])) requireFinite(std::string(name) + " row " + std::to_string(k), w[k]);
    };
    checkSpins(omegaI, "omega_i");
    checkSpins(omegaJ, "omega_j");
    if (wall_ && !omegaJ.empty()) throw std::invalid_argument("omega_j: a wall does not rotate; pass none");
    for (std::size_t k = 0; k < relPos.size(); ++k)
        if (!isFinite(relPos[k])) requireFinite("relative position row " + std::to_string(k), relPos[k]);

    checkDt();
    LawRecord rec;
    ScGeom g{};
    for (std::size_t k = 0; k < relPos.size(); ++k) {
        const Vector3r previous = started_ ? relativePosition() : relPos[k];
        xI_ = relPos[k];
        xJ_.setZero();
        vI_ = (relPos[k] - previous) / dt_;
        vJ_.setZero();
        wI_ = omegaI.empty() ? Vector3r::Zero() : omegaI[k];
        wJ_ = omegaJ.empty() ? Vector3r::Zero() : omegaJ[k];
        started_ = true;
        step(rec, g);
        if (wall_) wall_->position += wall_->velocity * dt_;
        time_ += dt_;
    }
    return rec;
}

LawRecord LawTester::collide(const Vector3r& vRel, const Vector3r& omegaI, const Vector3r& omegaJ,
                             Real gap, long maxSteps) {
    requireFinite("v_rel", vRel, "mm/µs");
    requireFinite("omega_i", omegaI, "1/µs");
    requireFinite("omega_j", omegaJ, "1/µs");
    requireNonNegative("gap", gap, "mm");
    if (maxSteps < 1) invalid("max_steps", maxSteps, ">= 1");
    if (wall_ && omegaJ.squaredNorm() > 0) throw std::invalid_argument("omega_j: a wall does not rotate; pass zero");

    checkDt();
    const Real clock = time_;
    reset();
    time_ = clock;
    started_ = true;
    if (wall_) {
        const Vector3r n = wall_->inwardNormal();
        xI_ = Vector3r::Zero();
        xI_[wall_->axis] = wall_->position;
        xI_ += (aI_ + gap) * n;
        vI_ = vRel;
        vI_[wall_->axis] += wall_->velocity;  // vRel is relative to the (moving) wall
    } else {
        // Centre-of-mass frame along z.
        xI_ = Vector3r(0, 0, aI_ + aJ_ + gap) * (massJ_ / (massI_ + massJ_));
        xJ_ = xI_ - Vector3r(0, 0, aI_ + aJ_ + gap);
        vI_ = vRel * (massJ_ / (massI_ + massJ_));
        vJ_ = vI_ - vRel;
        wJ_ = omegaJ;
    }
    wI_ = omegaI;

    LawRecord rec;
    ScGeom g{};
    bool touched = false;
    for (long k = 0; k < maxSteps; ++k) {
        const LudingForce f = step(rec, g);
        touched = touched || touching_;
        const Vector3r force = f.fn * g.normal + f.ft;
        const Vector3r nxft = cross(g.normal, f.ft);
        leapfrogTranslate(xI_, vI_, force, 1 / massI_, dt_);
        leapfrogRotate(wI_, -g.armI * nxft, 1 / inertiaI_, dt_);  // q_i = -a'_i n × f_t
        if (wall_) {
            wall_->position += wall_->velocity * dt_;
        } else {
            leapfrogTranslate(xJ_, vJ_, -force, 1 / massJ_, dt_);
            leapfrogRotate(wJ_, -g.armJ * nxft, 1 / inertiaJ_, dt_);  // q_j = -a'_j n × f_t
        }
        time_ += dt_;
        if (touched && !touching_) break;
    }
    return rec;
}

}  // namespace healdem

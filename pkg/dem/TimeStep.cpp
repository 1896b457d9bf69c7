#include "TimeStep.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "../core/Scene.hpp"

namespace healdem {

TimeStepInfo estimateTimeStep(std::vector<Oscillator> branches) {
    TimeStepInfo info;
    info.dtStable = std::numeric_limits<Real>::infinity();
    info.tc = std::numeric_limits<Real>::infinity();
    for (const Oscillator& o : branches) {
        if (!(o.k > 0) || !(o.m12 > 0)) continue;
        const Real omega = std::sqrt(o.k / o.m12);
        const Real zeta = o.gamma / (2 * std::sqrt(o.k * o.m12));
        const Real stable = 2 / omega * (std::sqrt(1 + zeta * zeta) - zeta);
        if (stable < info.dtStable) {
            info.dtStable = stable;
            info.stiffest = o.what;
        }
        info.tc = std::min(info.tc, kPi / omega);
    }
    info.dtRecommended = info.tc / 100;
    info.branches = std::move(branches);
    return info;
}

TimeStepInfo estimateTimeStep(const Scene& scene) {
    const Particles& p = scene.particles;
    if (p.size() == 0) throw std::invalid_argument("empty scene: add spheres before estimating the time step");
    // The two lightest particles form the lightest pair; a wall contact has m12 = m.
    Real m1 = std::numeric_limits<Real>::infinity(), m2 = m1, kcMax = scene.effects.kcReachable;
    for (std::size_t i = 0; i < p.size(); ++i) {
        if (p.mass[i] < m1) {
            m2 = m1;
            m1 = p.mass[i];
        } else if (p.mass[i] < m2) {
            m2 = p.mass[i];
        }
        kcMax = std::max(kcMax, p.kc[i]);
    }
    if (p.size() == 1) m2 = m1;
    const Real m12 = m1 * m2 / (m1 + m2);
    Real k2 = 0, kt = 0, gn = 0;
    for (const HealMat& m : scene.materials) {
        k2 = std::max(k2, m.k2);
        kt = std::max(kt, m.kt);
        gn = std::max(gn, m.gamma_n);
        kcMax = std::max(kcMax, m.kc);
    }
    std::vector<Oscillator> b = {{"k2, lightest sphere pair", k2, m12, gn},
                                 {"kc (adhesive branch), lightest sphere pair", kcMax, m12, gn}};
    // Tangential spring with rolling: effective mass m12 / (1 + m a²/I) = 2/7 m12 for spheres.
    if (scene.effects.friction) b.push_back({"kt with rotation, lightest sphere pair", kt, m12 * 2 / 7, 0});
    for (const Wall& w : scene.walls) {
        b.push_back({"k2, lightest sphere on wall " + w.name(), k2, m1, gn});
        b.push_back({"kc_wall (adhesive branch) of wall " + w.name(), w.kc, m1, gn});
    }
    return estimateTimeStep(b);
}

void checkTimeStep(Real dt, const TimeStepInfo& info, bool force, const std::function<void(const std::string&)>& warn,
                   const std::string& howToForce) {
    if (dt <= info.dtStable) return;
    std::ostringstream s;
    s.precision(4);
    s << "dt = " << dt << " µs is above the stability bound " << info.dtStable << " µs set by " << info.stiffest
      << " (tc = " << info.tc << " µs, recommended dt = " << info.dtRecommended << " µs)";
    if (!force) throw std::invalid_argument(s.str() + "; lower dt" + (howToForce.empty() ? "" : " or " + howToForce));
    if (warn) warn("WARNING: " + s.str() + "; running anyway because it was forced");
}

void checkTimeStep(const Scene& scene, bool force, const std::function<void(const std::string&)>& warn) {
    const TimeStepInfo info = estimateTimeStep(scene);
    checkTimeStep(scene.dt, info, force, warn, "set force_dt = True to run anyway");
    if (warn && scene.dt <= info.dtStable && scene.dt > kCoarseDtFactor * info.dtRecommended) {
        std::ostringstream s;
        s.precision(4);
        s << "WARNING: dt = " << scene.dt << " µs is " << scene.dt / info.dtRecommended
          << " times the recommended " << info.dtRecommended << " µs (tc/100, tc = " << info.tc << " µs, set by "
          << info.stiffest << "): stable, but a contact lasts only " << info.tc / scene.dt
          << " steps, so forces and energies are poorly resolved";
        warn(s.str());
    }
}

}  // namespace healdem

#include "TimeStep.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "../core/Scene.hpp"
#include "BackgroundDamping.hpp"

namespace healdem {

TimeStepInfo estimateTimeStep(std::vector<Oscillator> branches) {
    using Kind = Oscillator::Kind;
    TimeStepInfo info;
    for (const Oscillator& o : branches) {
        if (!(o.m12 > 0)) continue;
        if (o.kind == Kind::Adhesive) {
            if (o.k > 0 && std::sqrt(o.m12 / o.k) < info.growthTime) {
                info.growthTime = std::sqrt(o.m12 / o.k);
                info.steepest = o.what;
            }
            continue;
        }
        Real stable = TimeStepInfo::kInf;
        if (o.k > 0) {
            const Real omega = std::sqrt(o.k / o.m12);
            const Real zeta = o.gamma / (2 * std::sqrt(o.k * o.m12));
            stable = 2 / omega * (std::sqrt(1 + zeta * zeta) - zeta);
            if (o.kind == Kind::Normal) info.tc = std::min(info.tc, kPi / omega);
        } else if (o.gamma > 0) {
            stable = 2 * o.m12 / o.gamma;  // v (1 - γ Δt/m): |1 - γ Δt/m| < 1
        }
        if (stable < info.dtStable) {
            info.dtStable = stable;
            info.stiffest = o.what;
        }
    }
    info.dtRecommended = std::min(info.tc / 100, info.dtStable / 2);
    info.branches = std::move(branches);
    return info;
}

TimeStepInfo estimateTimeStep(const Scene& scene) {
    using Kind = Oscillator::Kind;
    const Particles& p = scene.particles;
    if (p.size() == 0) throw std::invalid_argument("empty scene: add spheres before estimating the time step");
    // The two lightest particles form the lightest pair; a wall contact has m12 = m (a fixed or
    // driven wall) or m m_w/(m + m_w) (a pressure-controlled wall of mass m_w).
    Real m1 = TimeStepInfo::kInf, m2 = m1, kcMax = scene.effects.kcReachable, totalMass = 0, iOverA2 = m1;
    for (std::size_t i = 0; i < p.size(); ++i) {
        if (p.mass[i] < m1) {
            m2 = m1;
            m1 = p.mass[i];
        } else if (p.mass[i] < m2) {
            m2 = p.mass[i];
        }
        kcMax = std::max(kcMax, p.kc[i]);
        iOverA2 = std::min(iOverA2, p.inertia(i) / (p.radius[i] * p.radius[i]));
    }
    totalMass = orderFreeSum(p.mass);  // the same numbers for any particle order
    if (p.size() == 1) m2 = m1;
    const Real m12 = m1 * m2 / (m1 + m2);
    // The constants of the materials the particles use (a material's kc is each particle's
    // starting kc, already in p.kc).
    std::vector<bool> used(scene.materials.size(), false);
    for (std::int32_t m : p.material)
        if (m >= 0 && static_cast<std::size_t>(m) < used.size()) used[m] = true;  // not validated yet
    Real k2 = 0, kt = 0, gn = 0, gt = 0;
    for (std::size_t m = 0; m < used.size(); ++m) {
        if (!used[m]) continue;
        const HealMat& mat = scene.materials[m];
        k2 = std::max(k2, mat.k2);
        kt = std::max(kt, mat.kt);
        gn = std::max(gn, mat.gamma_n);
        gt = std::max(gt, mat.gamma_t);
    }
    std::vector<Oscillator> b = {{"k2, lightest sphere pair", Kind::Normal, k2, m12, gn},
                                 {"kc (adhesive branch), lightest sphere pair", Kind::Adhesive, kcMax, m12, 0}};
    // Tangential spring with rolling: effective mass m12 / (1 + m a²/I) = 2/7 m12 for spheres.
    if (scene.effects.friction) b.push_back({"kt with rotation, lightest sphere pair", Kind::Tangential, kt, m12 * 2 / 7, gt});
    for (const Wall& w : scene.walls) {
        Real mw = TimeStepInfo::kInf;
        if (w.mode == WallMode::Pressure) mw = w.mass > 0 ? w.mass : defaultWallMass(totalMass, p.size());
        const Real m = std::isinf(mw) ? m1 : m1 * mw / (m1 + mw);
        b.push_back({"k2, lightest sphere on wall " + w.name(), Kind::Normal, k2, m, gn});
        b.push_back({"kc_wall (adhesive branch) of wall " + w.name(), Kind::Adhesive, w.kc, m1, 0});
    }
    for (const auto& e : scene.engines)
        if (const auto* d = dynamic_cast<const BackgroundDamping*>(e.get())) {
            b.push_back({"background damping gamma_b, lightest sphere", Kind::Damping, 0, m1, d->gammaB});
            if (scene.effects.rotation)
                b.push_back({"background damping gamma_br, lightest sphere", Kind::Damping, 0, iOverA2, d->gammaBr});
        }
    return estimateTimeStep(b);
}

void checkTimeStep(Real dt, const TimeStepInfo& info, bool force, const std::function<void(const std::string&)>& warn,
                   const std::string& howToForce) {
    std::ostringstream s;
    s.precision(4);
    if (dt > info.dtStable) {
        s << "dt = " << dt << " µs is above the stability bound " << info.dtStable << " µs set by " << info.stiffest
          << " (tc = " << info.tc << " µs, recommended dt = " << info.dtRecommended << " µs)";
        if (!force) throw std::invalid_argument(s.str() + "; lower dt" + (howToForce.empty() ? "" : " or " + howToForce));
        if (warn) warn("WARNING: " + s.str() + "; running anyway because it was forced");
        return;
    }
    if (!warn) return;
    if (dt > kCoarseDtFactor * info.dtRecommended) {
        s << "WARNING: dt = " << dt << " µs is " << dt / info.dtRecommended << " times the recommended "
          << info.dtRecommended << " µs (tc = " << info.tc << " µs): stable, but a contact lasts only "
          << info.tc / dt << " steps, so forces and energies are poorly resolved";
        warn(s.str());
        s.str("");
    }
    if (dt > info.growthTime / kAdhesiveSteps) {
        s << "WARNING: dt = " << dt << " µs resolves the steepest adhesive branch (" << info.steepest
          << ", growth time sqrt(m12/k'c) = " << info.growthTime << " µs) with " << info.growthTime / dt
          << " steps: it stays stable (it acts over a bounded overlap) but pull-off forces are resolved coarsely; "
          << "below " << info.growthTime / kAdhesiveSteps << " µs they are resolved by at least "
          << kAdhesiveSteps << " steps";
        warn(s.str());
    }
}

void checkTimeStep(const Scene& scene, bool force, const std::function<void(const std::string&)>& warn) {
    checkTimeStep(scene.dt, estimateTimeStep(scene), force, warn, "set force_dt = True to run anyway");
}

}  // namespace healdem

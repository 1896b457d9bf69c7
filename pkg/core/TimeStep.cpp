#include "TimeStep.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "Scene.hpp"

namespace healdem {

TimeStepInfo estimateTimeStep(std::vector<Oscillator> branches) {
    using Kind = Oscillator::Kind;
    TimeStepInfo info;
    std::string tcOf, relaxOf;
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
            if (o.kind == Kind::Normal && kPi / omega < info.tc) {
                info.tc = kPi / omega;
                tcOf = o.what;
            }
        } else if (o.gamma > 0) {
            stable = 2 * o.m12 / o.gamma;  // v (1 - γ Δt/m): |1 - γ Δt/m| < 1
            // Stable up to 2 m/γ, but resolved only well below m/γ (at m/γ a step stops the
            // motion dead): a hundredth of it, as tc/100 for a contact.
            if (o.m12 / o.gamma < info.relaxTime) {
                info.relaxTime = o.m12 / o.gamma;
                relaxOf = o.what;
            }
        }
        if (stable < info.dtStable) {
            info.dtStable = stable;
            info.stiffest = o.what;
        }
    }
    info.dtRecommended = std::min({info.tc / 100, info.dtStable / 2, info.relaxTime / 100});
    if (info.dtRecommended == info.tc / 100) {
        info.recommendedBy = "tc/100 of " + tcOf;
    } else if (info.dtRecommended == info.dtStable / 2) {
        info.recommendedBy = "half the stability bound set by " + info.stiffest;
    } else {
        info.recommendedBy = "a hundredth of the time constant m/γ of " + relaxOf;
    }
    info.branches = std::move(branches);
    return info;
}

TimeStepInfo estimateTimeStep(const Scene& scene) {
    if (scene.particles.size() == 0) throw std::invalid_argument("empty scene: add spheres before estimating the time step");
    std::vector<Oscillator> b;
    for (const auto& e : scene.engines) e->oscillators(scene, b);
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

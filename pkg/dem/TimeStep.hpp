// Time-step guidance (MODEL.md "Time-step guidance"). Every branch a contact can reach is an
// oscillator (or, on the adhesive branch, a negative spring) of stiffness k on a reduced mass m12;
// ω = sqrt(k/m12), tc = π/ω. Leapfrog is stable for Δt < 2/ω (sqrt(1 + ζ²) - ζ), ζ = γ/(2 sqrt(k m12));
// on the negative adhesive branch the same bound keeps the growth rate resolved. The scene's
// bound is the smallest over all branches; the recommended Δt is tc_min/100 (the paper's 5e-6 is
// about tc/100 for its lightest pair on k2).
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "../core/Math.hpp"

namespace healdem {

class Scene;

struct Oscillator {
    std::string what;  // e.g. "k2, lightest sphere pair"
    Real k;            // stiffness [mg/µs²]
    Real m12;          // reduced mass [mg]
    Real gamma;        // viscosity acting on it [mg/µs]
};

struct TimeStepInfo {
    Real tc = 0;             // π sqrt(m12/k) of the stiffest branch [µs]
    Real dtStable = 0;       // largest stable Δt [µs]
    Real dtRecommended = 0;  // tc / 100 [µs]
    std::string stiffest;    // which branch sets them
    std::vector<Oscillator> branches;
};

// A dt above this many times the recommended one (but below the bound) gets a warning.
constexpr Real kCoarseDtFactor = 5;

TimeStepInfo estimateTimeStep(std::vector<Oscillator> branches);
TimeStepInfo estimateTimeStep(const Scene& scene);

// Throws std::invalid_argument if dt > dtStable unless `force` (then `warn` gets the message);
// `howToForce`, if not empty, tells the user how to force it. The scene's version also warns for
// a dt above kCoarseDtFactor times the recommended one; an empty `warn` silences both warnings.
void checkTimeStep(Real dt, const TimeStepInfo& info, bool force, const std::function<void(const std::string&)>& warn,
                   const std::string& howToForce = "");
void checkTimeStep(const Scene& scene, bool force, const std::function<void(const std::string&)>& warn);

}  // namespace healdem

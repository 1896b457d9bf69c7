// Time-step guidance (MODEL.md "Time-step guidance"). Every branch a contact can reach is an
// oscillator of stiffness k on a reduced mass m12, ω = sqrt(k/m12), with a dashpot γ, ζ = γ/(2
// sqrt(k m12)); a pure dashpot (background damping) is one with k = 0. Three figures, kept apart:
//   - tc = π sqrt(m12/k2) of the lightest sphere pair: the contact duration, which sets the
//     recommended (and default) Δt = tc/100 (the paper's 5e-6 is tc/100 of its lightest pair);
//   - the stability bound of leapfrog over the positive branches (k2, kt with rolling, k2 against
//     a massive wall, the dashpots): Δt < 2/ω (sqrt(1 + ζ²) - ζ), or 2 m/γ for a pure dashpot.
//     A run refuses a Δt above it;
//   - the growth time sqrt(m12/k'c) of the steepest adhesive branch the scene can reach (particle
//     kc, kSH of a healing engine, kc_wall). That branch is a negative spring acting over a
//     bounded overlap, so no Δt makes it unstable: a Δt that resolves it poorly (more than a
//     fifth of the growth time) gets a warning, never a refusal.
#pragma once
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "Math.hpp"

namespace healdem {

class Scene;

struct Oscillator {
    enum class Kind { Normal, Tangential, Damping, Adhesive };
    std::string what;  // e.g. "k2, lightest sphere pair"
    Kind kind;
    Real k;            // stiffness [mg/µs²] (0 for a pure dashpot)
    Real m12;          // reduced mass [mg] (a moment of inertia over a² for rotation)
    Real gamma;        // viscosity acting on it [mg/µs]
};

struct TimeStepInfo {
    static constexpr Real kInf = std::numeric_limits<Real>::infinity();
    Real tc = kInf;             // π sqrt(m12/k2) of the lightest sphere pair [µs]
    Real dtStable = kInf;       // stability bound of the positive branches [µs]
    std::string stiffest;       // the branch that sets it
    Real growthTime = kInf;     // sqrt(m12/k'c) of the steepest adhesive branch [µs] (inf: none)
    std::string steepest;       // that branch
    Real relaxTime = kInf;      // m12/γ of the fastest pure dashpot (a damping's time constant) [µs]
    Real dtRecommended = kInf;  // min(tc/100, dtStable/2, relaxTime/100): the default dt [µs]
    std::string recommendedBy;  // which of the three sets it
    std::vector<Oscillator> branches;
};

// A dt above this many times the recommended one (but below the bound) gets a warning, as does
// one above 1/kAdhesiveSteps of the adhesive growth time.
constexpr Real kCoarseDtFactor = 5;
constexpr Real kAdhesiveSteps = 5;

TimeStepInfo estimateTimeStep(std::vector<Oscillator> branches);
// From the branches the scene's engines declare (Engine::oscillators); all figures infinite if
// none does (no engine computes contacts).
TimeStepInfo estimateTimeStep(const Scene& scene);

// Throws std::invalid_argument if dt > dtStable unless `force` (then `warn` gets the message);
// `howToForce`, if not empty, tells the user how to force it. Then warns (if `warn` is given) for
// a dt above kCoarseDtFactor times the recommended one and for an adhesive branch resolved by
// fewer than kAdhesiveSteps steps.
void checkTimeStep(Real dt, const TimeStepInfo& info, bool force, const std::function<void(const std::string&)>& warn,
                   const std::string& howToForce = "");
void checkTimeStep(const Scene& scene, bool force, const std::function<void(const std::string&)>& warn);

}  // namespace healdem

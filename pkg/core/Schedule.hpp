// Schedule: a scalar function of simulated time, evaluated in C++ inside the step loop (a wall's
// pressure p(t) or position x(t)), so that no Python runs per step. Each kind is closed-form and
// serialisable; Table (piecewise linear) expresses any other schedule.
#pragma once
#include <string>
#include <vector>

#include "Math.hpp"

namespace healdem {

struct Schedule {
    enum class Kind : int {
        Constant = 0,    // v0
        CosineRamp = 1,  // v0 before t0, v1 after t0 + T, half cosine between (smooth start and end)
        Cosine = 2,      // v0 + (A/2)(1 - cos(2π (t - t0)/T)) for t >= t0, v0 before
        Linear = 3,      // v0 + rate (t - t0) for t >= t0, v0 before
        Table = 4,       // piecewise linear through (times[k], values[k]); constant outside
    };
    Kind kind = Kind::Constant;
    Real v0 = 0, v1 = 0, t0 = 0, duration = 0, amplitude = 0, rate = 0;
    std::vector<Real> times, values;

    static Schedule constant(Real v);
    // Herbst & Luding's smooth pressure rise and co-sinusoidal release
    // p(t) = p_end + (p_start - p_end)(1 + cos(π (t - t0)/T))/2 are both cosine ramps.
    static Schedule cosineRamp(Real from, Real to, Real t0, Real duration);
    // The compression test's wall displacement δw(t) = (A/2)(1 - cos(2π t/τ)) (PROTOCOL.md B).
    static Schedule cosine(Real base, Real amplitude, Real period, Real t0);
    static Schedule linear(Real v0, Real rate, Real t0);
    static Schedule table(std::vector<Real> times, std::vector<Real> values);

    Real operator()(Real t) const;
    std::string describe() const;
    void validate(const std::string& name) const;  // throws std::invalid_argument naming `name`
};

}  // namespace healdem

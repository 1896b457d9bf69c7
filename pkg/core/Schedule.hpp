// Schedule: a scalar function of simulated time, evaluated in C++ inside the step loop (a wall's
// pressure p(t) or position x(t)), so that no Python runs per step. Each kind is closed-form and
// serialisable; Table (piecewise linear) expresses any other schedule.
#pragma once
#include <string>
#include <vector>

#include "Fields.hpp"
#include "Math.hpp"

namespace healdem {

#define SCHEDULE_FIELDS(F)                                                                          \
    F(Kind, kind, Kind::Constant, "", valid::oneOf(0, 4, " (constant, cosine ramp, cosine, linear, table)"), \
      ReadOnly, "the kind of function")                                                              \
    F(Real, v0, 0, "", valid::finite(), ReadOnly, "value (before t0)")                                 \
    F(Real, v1, 0, "", valid::finite(), ReadOnly, "cosine ramp: end value")                           \
    F(Real, t0, 0, "µs", valid::finite(), ReadOnly, "start time")                                      \
    F(Real, duration, 0, "µs", valid::finite(), ReadOnly, "cosine ramp: duration; cosine: period")     \
    F(Real, amplitude, 0, "", valid::finite(), ReadOnly, "cosine: amplitude")                          \
    F(Real, rate, 0, "1/µs", valid::finite(), ReadOnly, "linear: rate (value per µs)")                 \
    F(std::vector<Real>, times, {}, "µs", valid::finite(), ReadOnly, "table: increasing times")        \
    F(std::vector<Real>, values, {}, "", valid::finite(), ReadOnly, "table: values at the times")

// The values are in the unit of what the schedule drives: 1e9 Pa for a pressure, mm for a position.
struct Schedule {
    enum class Kind : int {
        Constant = 0,    // v0
        CosineRamp = 1,  // v0 before t0, v1 after t0 + T, half cosine between (smooth start and end)
        Cosine = 2,      // v0 + (A/2)(1 - cos(2π (t - t0)/T)) for t >= t0, v0 before
        Linear = 3,      // v0 + rate (t - t0) for t >= t0, v0 before
        Table = 4,       // piecewise linear through (times[k], values[k]); constant outside
    };
    HEALDEM_FIELDS(Schedule, SCHEDULE_FIELDS)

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
    void validate(const std::string& name = "Schedule") const;  // throws std::invalid_argument naming `name`
};

}  // namespace healdem

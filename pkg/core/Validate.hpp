// Parameter checks shared by every object that takes user input. Each failure throws
// std::invalid_argument (ValueError in Python) naming the parameter, the offending value with its
// unit (six significant digits) and the valid range, so a bad script fails at the line that set
// the value: "dt = -0.001 µs is invalid: must be > 0".
#pragma once
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "Math.hpp"

namespace healdem {

// A number as messages print it: six significant digits.
inline std::string sig6(Real v) {
    std::ostringstream s;
    s.precision(6);
    s << v;
    return s.str();
}
// A value with its unit ("0.001 µs"; no unit: dimensionless).
inline std::string withUnit(Real v, const std::string& unit) { return sig6(v) + (unit.empty() ? "" : " " + unit); }

[[noreturn]] inline void invalid(const std::string& name, Real value, const std::string& valid,
                                 const std::string& unit = "") {
    throw std::invalid_argument(name + " = " + withUnit(value, unit) + " is invalid: must be " + valid);
}
// Counts and indices print as integers, whatever their size.
[[noreturn]] inline void invalid(const std::string& name, long long value, const std::string& valid) {
    throw std::invalid_argument(name + " = " + std::to_string(value) + " is invalid: must be " + valid);
}
[[noreturn]] inline void invalid(const std::string& name, int value, const std::string& valid) {
    invalid(name, static_cast<long long>(value), valid);
}
[[noreturn]] inline void invalid(const std::string& name, long value, const std::string& valid) {
    invalid(name, static_cast<long long>(value), valid);
}

inline void requireFinite(const std::string& name, Real v, const std::string& unit = "") {
    if (!std::isfinite(v)) invalid(name, v, "a finite number", unit);
}

inline void requirePositive(const std::string& name, Real v, const std::string& unit = "") {
    requireFinite(name, v, unit);
    if (!(v > 0)) invalid(name, v, "> 0", unit);
}

inline void requireNonNegative(const std::string& name, Real v, const std::string& unit = "",
                               const std::string& note = "") {
    requireFinite(name, v, unit);
    if (!(v >= 0)) invalid(name, v, ">= 0" + note, unit);
}

inline void requireFinite(const std::string& name, const Vector3r& v, const std::string& unit = "") {
    for (int k = 0; k < 3; ++k) requireFinite(name + "[" + std::to_string(k) + "]", v[k], unit);
}

// The time step: > 0, or 0 for the scene's recommended one (fixed when the next run starts).
inline void requireDt(Real dt) {
    if (!(dt >= 0 && std::isfinite(dt)))
        invalid("dt", dt, "> 0 (or 0: the recommended dt, fixed when the next run starts)", "µs");
}

// Checks of row k of an array named `what` ("pos[3]" in messages); the name is only built for an
// offender, so a check over every particle costs no string work.
inline bool isFinite(const Vector3r& v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }
inline std::string rowName(const char* what, std::size_t k) { return std::string(what) + "[" + std::to_string(k) + "]"; }
inline void requireFiniteAt(const char* what, std::size_t k, const Vector3r& v, const char* unit = "") {
    if (!isFinite(v)) requireFinite(rowName(what, k), v, unit);
}
inline void requirePositiveAt(const char* what, std::size_t k, Real v, const char* unit = "") {
    if (!(v > 0 && std::isfinite(v))) requirePositive(rowName(what, k), v, unit);
}
inline void requireNonNegativeAt(const char* what, std::size_t k, Real v, const char* unit = "") {
    if (!(v >= 0 && std::isfinite(v))) requireNonNegative(rowName(what, k), v, unit);
}

}  // namespace healdem

// Parameter checks shared by every object that takes user input. Each failure throws
// std::invalid_argument (ValueError in Python) naming the parameter, the offending value and
// the valid range, so a bad script fails at the line that set the value.
#pragma once
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "Math.hpp"

namespace healdem {

[[noreturn]] inline void invalid(const std::string& name, Real value, const std::string& valid) {
    std::ostringstream s;
    s.precision(17);
    s << name << " = " << value << " is invalid: must be " << valid;
    throw std::invalid_argument(s.str());
}

inline void requireFinite(const std::string& name, Real v) {
    if (!std::isfinite(v)) invalid(name, v, "a finite number");
}

inline void requirePositive(const std::string& name, Real v) {
    requireFinite(name, v);
    if (!(v > 0)) invalid(name, v, "> 0");
}

inline void requireNonNegative(const std::string& name, Real v) {
    requireFinite(name, v);
    if (!(v >= 0)) invalid(name, v, ">= 0");
}

inline void requireFinite(const std::string& name, const Vector3r& v) {
    for (int k = 0; k < 3; ++k) requireFinite(name + "[" + std::to_string(k) + "]", v[k]);
}

// Checks of row k of an array named `what` ("pos[3]" in messages); the name is only built for an
// offender, so a check over every particle costs no string work.
inline bool isFinite(const Vector3r& v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }
inline std::string rowName(const char* what, std::size_t k) { return std::string(what) + "[" + std::to_string(k) + "]"; }
inline void requireFiniteAt(const char* what, std::size_t k, const Vector3r& v) {
    if (!isFinite(v)) requireFinite(rowName(what, k), v);
}
inline void requirePositiveAt(const char* what, std::size_t k, Real v) {
    if (!(v > 0 && std::isfinite(v))) requirePositive(rowName(what, k), v);
}
inline void requireNonNegativeAt(const char* what, std::size_t k, Real v) {
    if (!(v >= 0 && std::isfinite(v))) requireNonNegative(rowName(what, k), v);
}

}  // namespace healdem

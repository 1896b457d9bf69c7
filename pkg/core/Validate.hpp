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

}  // namespace healdem

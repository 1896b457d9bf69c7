#include "Schedule.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "Validate.hpp"

namespace healdem {

Schedule Schedule::constant(Real v) {
    Schedule s;
    s.v0 = v;
    s.validate("constant schedule");
    return s;
}

Schedule Schedule::cosineRamp(Real from, Real to, Real t0, Real duration) {
    Schedule s;
    s.kind = Kind::CosineRamp;
    s.v0 = from;
    s.v1 = to;
    s.t0 = t0;
    s.duration = duration;
    s.validate("cosine ramp");
    return s;
}

Schedule Schedule::cosine(Real base, Real amplitude, Real period, Real t0) {
    Schedule s;
    s.kind = Kind::Cosine;
    s.v0 = base;
    s.amplitude = amplitude;
    s.duration = period;
    s.t0 = t0;
    s.validate("cosine schedule");
    return s;
}

Schedule Schedule::linear(Real v0, Real rate, Real t0) {
    Schedule s;
    s.kind = Kind::Linear;
    s.v0 = v0;
    s.rate = rate;
    s.t0 = t0;
    s.validate("linear schedule");
    return s;
}

Schedule Schedule::table(std::vector<Real> times, std::vector<Real> values) {
    Schedule s;
    s.kind = Kind::Table;
    s.times = std::move(times);
    s.values = std::move(values);
    s.validate("table schedule");
    return s;
}

Real Schedule::operator()(Real t) const {
    switch (kind) {
        case Kind::Constant: return v0;
        case Kind::CosineRamp: {
            if (t <= t0) return v0;
            if (t >= t0 + duration) return v1;
            return v1 + (v0 - v1) * (1 + std::cos(kPi * (t - t0) / duration)) / 2;
        }
        case Kind::Cosine:
            return t <= t0 ? v0 : v0 + amplitude / 2 * (1 - std::cos(2 * kPi * (t - t0) / duration));
        case Kind::Linear: return t <= t0 ? v0 : v0 + rate * (t - t0);
        case Kind::Table: {
            if (t <= times.front()) return values.front();
            if (t >= times.back()) return values.back();
            const auto hi = std::upper_bound(times.begin(), times.end(), t);
            const std::size_t k = static_cast<std::size_t>(hi - times.begin());
            const Real w = (t - times[k - 1]) / (times[k] - times[k - 1]);
            return values[k - 1] + w * (values[k] - values[k - 1]);
        }
    }
    return v0;
}

std::string Schedule::describe() const {
    std::ostringstream s;
    s.precision(6);
    switch (kind) {
        case Kind::Constant: s << "constant " << v0; break;
        case Kind::CosineRamp: s << "cosine ramp " << v0 << " -> " << v1 << " over [" << t0 << ", " << t0 + duration << "]"; break;
        case Kind::Cosine: s << v0 << " + " << amplitude << "/2 (1 - cos(2 pi (t - " << t0 << ")/" << duration << "))"; break;
        case Kind::Linear: s << v0 << " + " << rate << " (t - " << t0 << ")"; break;
        case Kind::Table: s << "table of " << times.size() << " points on [" << times.front() << ", " << times.back() << "]"; break;
    }
    return s.str();
}

void Schedule::validate(const std::string& name) const {
    checkFields(*this, name + " ");
    if (kind == Kind::CosineRamp || kind == Kind::Cosine) requirePositive(name + " duration", duration, "µs");
    if (kind == Kind::Table) {
        if (times.size() < 1 || times.size() != values.size())
            throw std::invalid_argument(name + ": needs as many times as values, at least one (got " +
                                        std::to_string(times.size()) + " times, " +
                                        std::to_string(values.size()) + " values)");
        for (std::size_t k = 1; k < times.size(); ++k)
            if (!(times[k] > times[k - 1]))
                invalid(name + " times[" + std::to_string(k) + "]", times[k],
                        "greater than times[" + std::to_string(k - 1) + "] (times must increase)", "µs");
    }
}

}  // namespace healdem

// Fields: one registration per parameter, as YADE's attribute macro (YADE_CLASS_BASE_DOC_ATTRS).
// A class lists its fields once, one line each, in an X-macro
//
//     #define HEALMAT_FIELDS(F)
//         F(Real, density, 2, "mg/mm³", valid::above(0), Param, "particle density ρ")
//         ...  (each line ending in a backslash)
//     struct HealMat { HEALDEM_FIELDS(HealMat, HEALMAT_FIELDS) ... };
//
// which declares the members with their defaults and `eachField(visitor)`, a visit of
// (FieldInfo, member pointer) per field in list order. Everything else a field needs is derived
// from that visit: the range check with the valid range in the message (checkFields, here), the
// state file by name (pkg/core/FieldState.hpp), the Python keyword arguments, properties with
// units and docstrings and the repr (py/Fields.hpp), and the generated parameter table
// (doc/parameters.md). The Python and state-file name of a field is its C++ name in snake case
// (rebuildEvery -> rebuild_every).
#pragma once
#include <cmath>
#include <string>
#include <type_traits>
#include <vector>

#include "Math.hpp"
#include "Validate.hpp"

namespace healdem {

// Who sets a field: Param (a keyword argument and a writable property), Init (a keyword argument,
// then read-only: a wall's axis), ReadOnly (read-only, set by a method or by the run: a wall's
// pressure-mode mass), State (kept by the code and saved, not a parameter: a wall's last load).
enum class Access { Param, Init, ReadOnly, State };

// The valid values of a field. Reals other than Any must be finite; integers and enums use
// [lo, hi] as a closed range (OneOf).
struct Valid {
    enum Kind { Any, Finite, AtLeast, Above, Between, OneOf, Sign } kind = Any;
    Real lo = 0, hi = 0;
    const char* note = "";  // appended to the range in messages and docs: " (0: the default)"

    bool holds(Real v) const {
        switch (kind) {
            case Any: return true;
            case Finite: return std::isfinite(v);
            case AtLeast: return std::isfinite(v) && v >= lo;
            case Above: return std::isfinite(v) && v > lo;
            case Between: return std::isfinite(v) && v > lo && v < hi;
            case OneOf: return v >= lo && v <= hi;
            case Sign: return v == -1 || v == 1;
        }
        return false;
    }
    // "> 0", ">= 0 (0: ...)", "0 < phi_f < 1", "an integer from 0 to 2": what messages say it must be.
    std::string describe(const std::string& name) const {
        std::string s;
        switch (kind) {
            case Any: s = "anything"; break;
            case Finite: s = "a finite number"; break;
            case AtLeast: s = ">= " + sig6(lo); break;
            case Above: s = "> " + sig6(lo); break;
            case Between: s = sig6(lo) + " < " + name + " < " + sig6(hi); break;
            case OneOf: s = "an integer from " + sig6(lo) + " to " + sig6(hi); break;
            case Sign: s = "-1 or +1"; break;
        }
        return s + note;
    }
};

namespace valid {
constexpr Valid any() { return {Valid::Any, 0, 0, ""}; }
constexpr Valid finite(const char* note = "") { return {Valid::Finite, 0, 0, note}; }
constexpr Valid atLeast(Real lo, const char* note = "") { return {Valid::AtLeast, lo, 0, note}; }
constexpr Valid above(Real lo, const char* note = "") { return {Valid::Above, lo, 0, note}; }
constexpr Valid between(Real lo, Real hi, const char* note = "") { return {Valid::Between, lo, hi, note}; }
constexpr Valid oneOf(Real lo, Real hi, const char* note = "") { return {Valid::OneOf, lo, hi, note}; }
constexpr Valid sign(const char* note = "") { return {Valid::Sign, 0, 0, note}; }
}  // namespace valid

struct FieldInfo {
    const char* member;  // the C++ name
    const char* unit;    // "" for dimensionless
    Valid valid;
    Access access;
    const char* doc;
    // The Python, state-file and docs name: the C++ name in snake case.
    std::string name() const {
        std::string s;
        for (const char* c = member; *c; ++c) {
            if (*c >= 'A' && *c <= 'Z') {
                s += '_';
                s += static_cast<char>(*c - 'A' + 'a');
            } else {
                s += *c;
            }
        }
        return s;
    }
};

#define HEALDEM_FIELD_MEMBER(type, name, def, unit, range, access, doc) type name = def;
#define HEALDEM_FIELD_VISIT(type, name, def, unit, range, access, doc) \
    v(::healdem::FieldInfo{#name, unit, range, ::healdem::Access::access, doc}, &Self::name);
// Declares the fields of LIST as members of Cls and `Cls::eachField(v)`.
#define HEALDEM_FIELDS(Cls, LIST)                   \
    LIST(HEALDEM_FIELD_MEMBER)                      \
    template <class V>                              \
    static void eachField(V&& v) {                  \
        using Self = Cls;                           \
        LIST(HEALDEM_FIELD_VISIT)                   \
    }

// The range check of one value; `what` names it in the message ("HealMat.k1").
template <class M>
void checkField(const std::string& what, const M& value, const FieldInfo& f) {
    if constexpr (std::is_same_v<M, Real>) {
        if (!f.valid.holds(value)) invalid(what, value, f.valid.describe(f.name()), f.unit);
    } else if constexpr (std::is_same_v<M, std::vector<Real>>) {
        for (std::size_t k = 0; k < value.size(); ++k) checkField(rowName(what.c_str(), k), value[k], f);
    } else if constexpr (std::is_enum_v<M> || std::is_integral_v<M>) {
        if (!std::is_same_v<M, bool> && !f.valid.holds(static_cast<Real>(value)))
            invalid(what, static_cast<long long>(value), f.valid.describe(f.name()));
    }
}

// Every field's range check, in list order; messages name `prefix` + the field ("HealMat.k1").
template <class T>
void checkFields(const T& o, const std::string& prefix) {
    T::eachField([&](const FieldInfo& f, auto member) { checkField(prefix + f.name(), o.*member, f); });
}

}  // namespace healdem

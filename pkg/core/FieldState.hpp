// The fields of a class (pkg/core/Fields.hpp) in a state file, by name: `<group>.fields` (their
// count), then each as `<group>.<name>`. Loading assigns them by name, so a file written before a
// field existed loads (the field keeps its default) and one that names a field this healdem does
// not know is refused. Format 1 files (before the field tables) stored engines' fields by name in
// list order without the count: read as such.
#pragma once
#include <algorithm>
#include <string>
#include <type_traits>
#include <vector>

#include "Fields.hpp"
#include "StateFile.hpp"

namespace healdem {

namespace field_state {
template <class M>
void save(StateWriter& w, const std::string& name, const M& v) {
    if constexpr (std::is_same_v<M, Real>) w.real(name, v);
    else if constexpr (std::is_same_v<M, std::vector<Real>>) w.reals(name, v);
    else w.integer(name, static_cast<std::int64_t>(v));  // integers, enums, flags
}
template <class M>
void load(StateReader& r, const std::string& name, M& v, const FieldInfo& f) {
    if constexpr (std::is_same_v<M, Real>) {
        v = r.real(name);
    } else if constexpr (std::is_same_v<M, std::vector<Real>>) {
        v = r.reals(name);
    } else if constexpr (std::is_same_v<M, bool>) {
        v = r.integer(name) != 0;
    } else {
        // Integers and enums are checked here: later code indexes or switches by them.
        const std::int64_t i = r.integer(name);
        if (!f.valid.holds(static_cast<Real>(i)))
            r.fail(name + " = " + std::to_string(i) + " is out of range: must be " + f.valid.describe(f.name()));
        v = static_cast<M>(i);
    }
}
}  // namespace field_state

template <class T>
void saveFields(StateWriter& w, const std::string& group, const T& o) {
    std::int64_t n = 0;
    T::eachField([&](const FieldInfo&, auto) { ++n; });
    w.integer(group + ".fields", n);
    T::eachField([&](const FieldInfo& f, auto m) { field_state::save(w, group + "." + f.name(), o.*m); });
}

template <class T>
void loadFields(StateReader& r, const std::string& group, T& o) {
    if (!r.next(group + ".fields")) {  // format 1
        T::eachField([&](const FieldInfo& f, auto m) { field_state::load(r, group + "." + f.name(), o.*m, f); });
        return;
    }
    const std::int64_t n = r.integer(group + ".fields");
    std::vector<std::string> seen;
    for (std::int64_t k = 0; k < n; ++k) {
        const std::string name = r.nextName();
        if (std::find(seen.begin(), seen.end(), name) != seen.end()) r.fail("field '" + name + "' appears twice");
        seen.push_back(name);
        bool known = false;
        T::eachField([&](const FieldInfo& f, auto m) {
            if (!known && name == group + "." + f.name()) {
                known = true;
                field_state::load(r, name, o.*m, f);
            }
        });
        if (!known) r.fail("unknown field '" + name + "' (a file of a newer healdem?)");
    }
}

// Format 1 kept a material's fields as one array `name` of reals in list order.
template <class T>
void loadFieldsPositional(StateReader& r, const std::string& name, T& o) {
    const std::vector<Real> v = r.reals(name);
    std::size_t k = 0;
    T::eachField([&](const FieldInfo&, auto m) {
        if constexpr (std::is_same_v<std::remove_reference_t<decltype(o.*m)>, Real>)
            if (k < v.size()) o.*m = v[k];
        ++k;
    });
    if (k != v.size()) r.fail(name + ": expected " + std::to_string(k) + " numbers, found " + std::to_string(v.size()));
}

}  // namespace healdem

// The fields of a class (pkg/core/Fields.hpp) in a state file, by name: `<group>.fields` (their
// count), then each as `<group>.<name>`. Loading assigns them by name, so a file written before a
// field existed loads (the field keeps its default) and one that names a field this healdem does
// not know is refused. Format 1 files (before the field tables) stored each group's fields in an
// order of their own without the count: their layout is frozen as data (kFormat1), so a field
// added to a class since keeps its default when such a file loads.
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

// Format 1's layout, frozen (the last writer before the field tables): per group, its fields in
// file order. Engines stored them one by one by name; a material as one array of reals.
struct Format1Group {
    const char* group;
    std::vector<const char*> fields;
};
inline const std::vector<Format1Group> kFormat1 = {
    {"background_damping", {"gamma_b", "gamma_br"}},
    {"interaction_loop", {"general_kernel", "wall_geometry", "adopt_overlaps"}},
    {"collider", {"skin", "rebuild_every"}},
    {"recorder", {"interval"}},
    {"material", {"density", "k1", "k2", "kc", "kt", "mu", "gamma_n", "gamma_t", "phi_f"}},
};

inline const std::vector<const char*>& format1Fields(const StateReader& r, const std::string& group) {
    for (const Format1Group& g : kFormat1)
        if (group == g.group) return g.fields;
    r.fail("format 1 has no group '" + group + "'");
}

// Today's field `name` of T, given to fn(info, member pointer); false if T has none.
template <class T, class Fn>
bool withField(const std::string& name, Fn&& fn) {
    bool found = false;
    T::eachField([&](const FieldInfo& f, auto m) {
        if (!found && name == f.name()) {
            found = true;
            fn(f, m);
        }
    });
    return found;
}

template <class T>
void loadFields(StateReader& r, const std::string& group, T& o) {
    if (r.version() == 1) {  // format 1 (in format 2 a group without its count is refused, naming it)
        for (const char* name : format1Fields(r, group))
            if (!withField<T>(name, [&](const FieldInfo& f, auto m) { field_state::load(r, group + "." + name, o.*m, f); }))
                r.fail(group + "." + name + ": a format 1 field this healdem no longer has");
        return;
    }
    const std::int64_t n = r.integer(group + ".fields");
    std::vector<std::string> seen;
    for (std::int64_t k = 0; k < n; ++k) {
        const std::string name = r.nextName();
        if (std::find(seen.begin(), seen.end(), name) != seen.end()) r.fail("field '" + name + "' appears twice");
        seen.push_back(name);
        const std::string prefix = group + ".";
        const bool known = name.compare(0, prefix.size(), prefix) == 0 &&
                           withField<T>(name.substr(prefix.size()),
                                        [&](const FieldInfo& f, auto m) { field_state::load(r, name, o.*m, f); });
        if (!known) r.fail("unknown field '" + name + "' (a file of a newer healdem?)");
    }
}

// Format 1 kept a material's fields as one array `group` of reals, in kFormat1's order.
template <class T>
void loadFieldsPositional(StateReader& r, const std::string& group, T& o) {
    const std::vector<Real> v = r.reals(group);
    const std::vector<const char*>& names = format1Fields(r, group);
    if (v.size() != names.size())
        r.fail(group + ": expected " + std::to_string(names.size()) + " numbers, found " + std::to_string(v.size()));
    for (std::size_t k = 0; k < names.size(); ++k) {
        const bool assigned = withField<T>(names[k], [&](const FieldInfo&, auto m) {
            if constexpr (std::is_same_v<std::remove_reference_t<decltype(o.*m)>, Real>) o.*m = v[k];
        });
        if (!assigned) r.fail(group + "." + names[k] + ": a format 1 field this healdem no longer has");
    }
}

}  // namespace healdem

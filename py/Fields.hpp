// The Python face of a field table (pkg/core/Fields.hpp): construction from keyword arguments
// (or positional ones, in list order), one property per field with its unit, valid range and
// doc, the repr, and `_fields`, the table itself (healdem.parameters, doc/parameters.md).
// Setting a property validates the whole object and keeps its previous value if that fails.
#pragma once
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "../pkg/core/Engine.hpp"
#include "../pkg/core/Fields.hpp"

namespace healdem::py_fields {

namespace py = pybind11;

template <class M>
const char* typeName() {
    if constexpr (std::is_same_v<M, Real>) return "float";
    else if constexpr (std::is_same_v<M, bool>) return "bool";
    else if constexpr (std::is_integral_v<M>) return "int";
    else if constexpr (std::is_same_v<M, std::vector<Real>>) return "list of float";
    else return "enum";
}

// A Python value as the field's type; a TypeError naming `what` otherwise.
template <class M>
M cast(const py::handle& v, const std::string& what) {
    const char* need = std::is_same_v<M, Real> ? "a number"
                       : std::is_same_v<M, bool> ? "True or False"
                       : std::is_integral_v<M> ? "an integer"
                                               : "a list of numbers";
    if constexpr (std::is_same_v<M, bool>) {
        if (!py::isinstance<py::bool_>(v) && std::string(Py_TYPE(v.ptr())->tp_name) != "numpy.bool_")
            throw py::type_error(what + " = " + std::string(py::repr(v)) + " is invalid: must be " + need);
    }
    if constexpr (std::is_integral_v<M> && !std::is_same_v<M, bool>) {
        if (py::isinstance<py::bool_>(v))
            throw py::type_error(what + " = " + std::string(py::repr(v)) + " is invalid: must be " + need);
    }
    try {
        return v.cast<M>();
    } catch (const py::cast_error&) {
        throw py::type_error(what + " = " + std::string(py::repr(v)) + " is invalid: must be " + need);
    }
}

template <class M>
std::string repr(const M& v) {
    if constexpr (std::is_same_v<M, Real>) return py::repr(py::float_(v));
    else if constexpr (std::is_same_v<M, bool>) return v ? "True" : "False";
    else if constexpr (std::is_integral_v<M>) return std::to_string(v);
    else if constexpr (std::is_enum_v<M>) return py::str(py::cast(v));
    else return py::repr(py::cast(v));
}

inline bool settable(const FieldInfo& f) { return f.access == Access::Param || f.access == Access::Init; }

template <class T>
std::vector<std::string> settableNames() {
    std::vector<std::string> names;
    T::eachField([&](const FieldInfo& f, auto) {
        if (settable(f)) names.push_back(f.name());
    });
    return names;
}

inline std::string joined(const std::vector<std::string>& names) {
    std::string s;
    for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
    return s.empty() ? "none" : s;
}

// Sets the fields given as arguments (positional ones in list order), unvalidated.
template <class T>
void assign(T& o, const std::string& cls, const py::args& args, const py::kwargs& kw) {
    const std::vector<std::string> names = settableNames<T>();
    if (args.size() > names.size())
        throw py::type_error(cls + "() takes at most " + std::to_string(names.size()) + " positional arguments (" +
                             joined(names) + "), " + std::to_string(args.size()) + " given");
    auto set = [&](const std::string& key, const py::handle& value) {
        T::eachField([&](const FieldInfo& f, auto m) {
            using M = std::decay_t<decltype(o.*m)>;
            if (f.name() == key) o.*m = cast<M>(value, cls + "." + key);
        });
    };
    for (std::size_t k = 0; k < args.size(); ++k) set(names[k], args[k]);
    for (auto item : kw) {
        const std::string key = py::str(item.first);
        const auto at = std::find(names.begin(), names.end(), key);
        if (at == names.end())
            throw py::type_error(cls + "() got an unknown parameter '" + key + "'; valid: " + joined(names));
        if (static_cast<std::size_t>(at - names.begin()) < args.size())
            throw py::type_error(cls + "() got " + key + " twice (positionally and by keyword)");
        set(key, item.second);
    }
}

// `Cls(a=1.0, b=2)`: the construction of an object or engine: the given fields, then validate().
template <class T>
auto init(const std::string& cls) {
    return py::init([cls](const py::args& args, const py::kwargs& kw) {
        if constexpr (std::is_base_of_v<Engine, T>) {
            auto o = std::make_shared<T>();
            assign(*o, cls, args, kw);
            o->validate();
            return o;
        } else {
            T o;
            assign(o, cls, args, kw);
            o.validate();
            return o;
        }
    });
}

template <class T>
std::string reprOf(const T& o, const std::string& cls) {
    std::string s;
    T::eachField([&](const FieldInfo& f, auto m) {
        if (settable(f)) s += (s.empty() ? "" : ", ") + f.name() + "=" + repr(o.*m);
    });
    return cls + "(" + s + ")";
}

inline std::string docOf(const FieldInfo& f, const char* type) {
    std::string d = f.doc;
    d += std::string(" [") + (*f.unit ? f.unit : "-") + "]";
    if (f.valid.kind != Valid::Any) d += "; valid: " + f.valid.describe(f.name());
    if (!settable(f) || f.access == Access::Init) d += " (read-only)";
    return d + " (" + type + ")";
}

// The properties, repr and `_fields` of a bound class.
template <class T, class PyClass>
void bind(PyClass& cls, const std::string& name) {
    py::list table;
    const T defaults{};
    T::eachField([&](const FieldInfo& f, auto m) {
        using M = std::decay_t<decltype(defaults.*m)>;
        const std::string key = f.name();
        const std::string doc = docOf(f, typeName<M>());
        if (f.access == Access::Param) {
            cls.def_property(
                key.c_str(), [m](const T& o) { return o.*m; },
                [m, what = name + "." + key](T& o, const py::object& v) {
                    const M value = cast<M>(v, what);
                    const M old = o.*m;
                    o.*m = value;
                    try {
                        o.validate();
                    } catch (...) {
                        o.*m = old;
                        throw;
                    }
                },
                doc.c_str());
        } else {
            cls.def_property_readonly(key.c_str(), [m](const T& o) { return o.*m; }, doc.c_str());
        }
        if (f.access == Access::State) return;
        py::dict row;
        row["name"] = key;
        row["type"] = typeName<M>();
        row["default"] = repr(defaults.*m);
        row["unit"] = f.unit;
        row["valid"] = f.valid.kind == Valid::Any ? std::string() : f.valid.describe(key);
        row["access"] = f.access == Access::Param ? "parameter" : f.access == Access::Init ? "constructor" : "read-only";
        row["doc"] = f.doc;
        table.append(row);
    });
    cls.def("__repr__", [name](const T& o) { return reprOf(o, name); });
    cls.attr("_fields") = table;
}

}  // namespace healdem::py_fields

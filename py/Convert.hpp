// numpy <-> C++ conversions shared by the binding files.
#pragma once
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>
#include <vector>

#include "../pkg/core/Math.hpp"

namespace healdem::py_convert {

namespace py = pybind11;

// An (N,3) array-like as 3-vectors (None: empty); a wrong shape is a ValueError naming `name`.
inline std::vector<Vector3r> rows3(const py::object& obj, const char* name) {
    std::vector<Vector3r> out;
    if (obj.is_none()) return out;
    auto a = py::array_t<Real, py::array::c_style | py::array::forcecast>::ensure(obj);
    if (!a) throw py::value_error(std::string(name) + ": expected an array of shape (N, 3)");
    if (a.ndim() != 2 || a.shape(1) != 3)
        throw py::value_error(std::string(name) + ": got an array of shape " +
                              std::string(py::str(py::getattr(a, "shape"))) + ", need (N, 3)");
    auto r = a.unchecked<2>();
    out.resize(static_cast<std::size_t>(r.shape(0)));
    for (py::ssize_t k = 0; k < r.shape(0); ++k) out[k] = Vector3r(r(k, 0), r(k, 1), r(k, 2));
    return out;
}

// Copies as numpy arrays: (N,) of scalars, (N,3) of 3-vectors.
inline py::array_t<Real> column(const std::vector<Real>& v) { return py::array_t<Real>(v.size(), v.data()); }

inline py::array_t<Real> column(const std::vector<Vector3r>& v) {
    py::array_t<Real> a({static_cast<py::ssize_t>(v.size()), py::ssize_t(3)});
    auto w = a.mutable_unchecked<2>();
    for (std::size_t k = 0; k < v.size(); ++k)
        for (int c = 0; c < 3; ++c) w(k, c) = v[k][c];
    return a;
}

}  // namespace healdem::py_convert

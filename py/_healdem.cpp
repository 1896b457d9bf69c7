// Python bindings of healdem's C++ core (module healdem._healdem; the package healdem re-exports
// it). Values cross as numpy arrays; every setter validates, so an invalid value raises
// ValueError at the line that set it and the object keeps its previous, valid state.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "../pkg/core/Wall.hpp"
#include "Convert.hpp"
#include "../pkg/dem/HealMat.hpp"
#include "../pkg/dem/Ip2_HealMat_HealMat_HealPhys.hpp"
#include "../pkg/dem/LawTester.hpp"

namespace py = pybind11;
using namespace healdem;
using healdem::py_convert::column;
using healdem::py_convert::rows3;

namespace {

// A validated read/write attribute: the setter edits a copy, validates it, then commits.
template <class T, class Cls>
void validatedField(Cls& cls, const char* name, Real T::*field, const char* doc) {
    cls.def_property(
        name, [field](const T& o) { return o.*field; },
        [field](T& o, Real v) {
            T copy = o;
            copy.*field = v;
            copy.validate();
            o = copy;
        },
        doc);
}

std::string num(Real v) { return py::repr(py::float_(v)); }

py::dict toDict(const LawRecord& r) {
    py::dict d;
    d["t"] = column(r.t);
    d["delta"] = column(r.delta);
    d["delta_dot"] = column(r.deltaDot);
    d["f_hys"] = column(r.fHys);
    d["fn"] = column(r.fn);
    d["delta_max"] = column(r.deltaMax);
    d["normal"] = column(r.normal);
    d["ft"] = column(r.ft);
    d["xi"] = column(r.xi);
    d["rel_pos"] = column(r.relPos);
    d["rel_vel"] = column(r.relVel);
    d["branch"] = py::array_t<int>(r.branch.size(), r.branch.data());
    py::array_t<bool> slip(r.slip.size());
    for (std::size_t k = 0; k < r.slip.size(); ++k) slip.mutable_at(k) = r.slip[k] != 0;
    d["slip"] = slip;
    return d;
}

}  // namespace

void bindScene(py::module_& m);  // bind_scene.cpp

PYBIND11_MODULE(_healdem, m) {
    m.doc() = "healdem C++ core: Luding's contact law, its functors and the two-particle LawTester";

    auto mat = py::class_<HealMat>(m, "HealMat", R"doc(
Material of Luding's elasto-plastic, adhesive, viscous, frictional contact law.
Defaults: Herbst & Luding 2008, Table 1. Units: mm, mg, µs.
Keyword construction sets all given attributes, then validates them together.)doc");
    mat.def(py::init([](py::kwargs kw) {
                HealMat o;
                for (auto item : kw) {
                    const std::string key = py::str(item.first);
                    Real v;
                    try {
                        v = item.second.cast<Real>();
                    } catch (const py::cast_error&) {
                        throw py::type_error("HealMat(): " + key + " = " + std::string(py::repr(item.second)) +
                                             " is invalid: must be a number");
                    }
                    if (key == "density") o.density = v;
                    else if (key == "k1") o.k1 = v;
                    else if (key == "k2") o.k2 = v;
                    else if (key == "kc") o.kc = v;
                    else if (key == "kt") o.kt = v;
                    else if (key == "mu") o.mu = v;
                    else if (key == "gamma_n") o.gamma_n = v;
                    else if (key == "gamma_t") o.gamma_t = v;
                    else if (key == "phi_f") o.phi_f = v;
                    else
                        throw py::type_error("HealMat() got an unknown attribute '" + key +
                                             "'; valid: density, k1, k2, kc, kt, mu, gamma_n, gamma_t, phi_f");
                }
                o.validate();
                return o;
            }));
    validatedField<HealMat>(mat, "density", &HealMat::density, "ρ [mg/mm³], > 0");
    validatedField<HealMat>(mat, "k1", &HealMat::k1, "virgin loading stiffness [mg/µs²], 0 < k1 < k2");
    validatedField<HealMat>(mat, "k2", &HealMat::k2, "maximal un/reloading stiffness [mg/µs²], > k1");
    validatedField<HealMat>(mat, "kc", &HealMat::kc, "initial adhesion stiffness of each particle [mg/µs²], >= 0");
    validatedField<HealMat>(mat, "kt", &HealMat::kt, "tangential stiffness [mg/µs²], >= 0");
    validatedField<HealMat>(mat, "mu", &HealMat::mu, "Coulomb friction coefficient [-], >= 0");
    validatedField<HealMat>(mat, "gamma_n", &HealMat::gamma_n, "normal viscosity γn [mg/µs], >= 0");
    validatedField<HealMat>(mat, "gamma_t", &HealMat::gamma_t, "tangential viscosity γt [mg/µs], >= 0");
    validatedField<HealMat>(mat, "phi_f", &HealMat::phi_f, "plastic overlap φf [-], 0 < φf < 1");
    mat.def("__repr__", [](const HealMat& o) {
        return "HealMat(density=" + num(o.density) +
               ", k1=" + num(o.k1) + ", k2=" + num(o.k2) +
               ", kc=" + num(o.kc) + ", kt=" + num(o.kt) +
               ", mu=" + num(o.mu) +
               ", gamma_n=" + num(o.gamma_n) +
               ", gamma_t=" + num(o.gamma_t) +
               ", phi_f=" + num(o.phi_f) + ")";
    });

    auto wall = py::class_<Wall>(m, "Wall", R"doc(
Axis-aligned planar wall. axis: 0, 1, 2 (x, y, z); side: -1 for the minus wall (pushes towards
+axis), +1 for the plus wall. position [mm] and velocity [mm/µs] along axis; mu: wall friction;
kc: wall adhesion [mg/µs²], used unmixed as the contact's k'c.)doc");
    wall.def(py::init([](int axis, int side, Real position, Real velocity, Real mu, Real kc) {
                 Wall w;
                 w.axis = axis;
                 w.side = side;
                 w.position = position;
                 w.velocity = velocity;
                 w.mu = mu;
                 w.kc = kc;
                 w.validate();
                 return w;
             }),
             py::arg("axis") = 2, py::arg("side") = -1, py::arg("position") = 0.0,
             py::arg("velocity") = 0.0, py::arg("mu") = 0.0, py::arg("kc") = 0.0);
    validatedField<Wall>(wall, "position", &Wall::position, "plane coordinate along axis [mm]");
    validatedField<Wall>(wall, "velocity", &Wall::velocity, "plane velocity along axis [mm/µs]");
    validatedField<Wall>(wall, "mu", &Wall::mu, "wall friction μ_wall [-], >= 0");
    validatedField<Wall>(wall, "kc", &Wall::kc, "wall adhesion kc_wall [mg/µs²], >= 0");
    wall.def_readonly("axis", &Wall::axis, "0, 1, 2 for x, y, z [-]")
        .def_readonly("side", &Wall::side, "-1: the minus wall (pushes towards +axis), +1: the plus wall [-]");
    wall.def_property_readonly("name", &Wall::name, "'x-', 'x+', ..., 'z+'");
    wall.def_property_readonly("inward_normal", &Wall::inwardNormal, "unit normal into the sample [-]");
    wall.def("__repr__", [](const Wall& w) {
        return "Wall('" + w.name() + "', position=" + num(w.position) +
               ", velocity=" + num(w.velocity) +
               ", mu=" + num(w.mu) + ", kc=" + num(w.kc) + ")";
    });

    py::class_<HealPhys>(m, "HealPhys", "Constants of one contact, made by the Ip2 functor when it starts.")
        .def_readonly("k1", &HealPhys::k1, "virgin loading stiffness [mg/µs²]")
        .def_readonly("k2", &HealPhys::k2, "un/reloading stiffness [mg/µs²]")
        .def_readonly("kt", &HealPhys::kt, "tangential stiffness [mg/µs²]")
        .def_readonly("gamma_n", &HealPhys::gamma_n, "normal viscosity [mg/µs]")
        .def_readonly("gamma_t", &HealPhys::gamma_t, "tangential viscosity [mg/µs]")
        .def_readonly("mu", &HealPhys::mu, "Coulomb friction coefficient [-]")
        .def_readonly("delta_f", &HealPhys::deltaF, "δf = φf a12 [mm]")
        .def_readonly("delta_star", &HealPhys::deltaStar, "δ* = k2 δf/(k2 - k1) [mm]");

    py::enum_<Branch>(m, "Branch", "Branch of the normal force law that acted in a step.")
        .value("NONE", Branch::None)
        .value("LOADING", Branch::Loading)
        .value("UNLOADING", Branch::Unloading)
        .value("LIMIT", Branch::Limit)
        .value("ADHESIVE", Branch::Adhesive);

    m.def("harmonic_mean", &harmonicMean, py::arg("a"), py::arg("b"),
          "2ab/(a+b), 0 when either is 0: how two particles' kc (and differing stiffnesses) mix.");

    py::class_<LawTester>(m, "LawTester", R"doc(
Two bodies, sphere i and a partner j (a sphere or a Wall), driven through the production
Ig2 -> Ip2 -> Law2 chain. drive() prescribes the motion, collide() integrates it. Both return a
dict of numpy arrays, one row per step: t, delta, delta_dot, f_hys, fn, delta_max, normal (N,3),
ft (N,3), xi (N,3), rel_pos (N,3), rel_vel (N,3), branch (Branch values), slip.)doc")
        .def(py::init<const HealMat&, const HealMat&, Real, Real, Real>(), py::arg("mat_i"), py::arg("mat_j"),
             py::arg("radius_i") = 0.005, py::arg("radius_j") = 0.005, py::arg("dt") = 5e-6)
        .def(py::init<const HealMat&, const Wall&, Real, Real>(), py::arg("mat_i"), py::arg("wall"),
             py::arg("radius_i") = 0.005, py::arg("dt") = 5e-6)
        .def(
            "drive",
            [](LawTester& t, const py::object& relPos, const py::object& omegaI, const py::object& omegaJ) {
                return toDict(t.drive(rows3(relPos, "rel_pos"), rows3(omegaI, "omega_i"), rows3(omegaJ, "omega_j")));
            },
            py::arg("rel_pos"), py::arg("omega_i") = py::none(), py::arg("omega_j") = py::none(),
            R"doc(Prescribed motion. rel_pos (N,3): r_i - r_j per step [mm] (for a wall: the
sphere's position); velocities are backward differences; omega_i, omega_j (N,3) spins [1/µs].)doc")
        .def(
            "collide",
            [](LawTester& t, const Vector3r& v, const Vector3r& wi, const Vector3r& wj, Real gap, long maxSteps) {
                return toDict(t.collide(v, wi, wj, gap, maxSteps));
            },
            py::arg("v_rel"), py::arg("omega_i") = Vector3r::Zero(), py::arg("omega_j") = Vector3r::Zero(),
            py::arg("gap") = 0.0, py::arg("max_steps") = 1000000,
            R"doc(Free collision from a gap [mm] along z (a wall: its normal) with relative velocity
v_rel [mm/µs] (relative to a wall's own velocity), until the bodies separate after touching
or max_steps (every step is recorded: about 200 bytes a step).)doc")
        .def("reset", &LawTester::reset)
        .def_property("kc_i", &LawTester::kcI, &LawTester::setKcI, "particle i's current kc [mg/µs²]")
        .def_property("kc_j", &LawTester::kcJ, &LawTester::setKcJ, "particle j's current kc [mg/µs²]")
        .def_property_readonly("contact_kc", &LawTester::contactKc, "k'c the law uses now")
        .def_property_readonly("wall", py::overload_cast<>(&LawTester::wall), py::return_value_policy::reference_internal)
        .def_property_readonly("has_wall", &LawTester::hasWall)
        .def_property_readonly("phys", &LawTester::phys, "constants of the current (or last) contact")
        .def_property_readonly("delta_max", [](const LawTester& t) { return t.history().deltaMax; })
        .def_property_readonly("xi", [](const LawTester& t) { return t.history().xi; })
        .def_property_readonly("touching", &LawTester::touching)
        .def_property_readonly("time", &LawTester::time)
        .def_property_readonly("dt", &LawTester::dt)
        .def_property_readonly("radius_i", &LawTester::radiusI)
        .def_property_readonly("radius_j", &LawTester::radiusJ, "0 for a wall")
        .def_property_readonly("mass_i", &LawTester::massI)
        .def_property_readonly("mass_j", &LawTester::massJ, "0 for a wall (infinite mass)")
        .def_property_readonly("relative_velocity", &LawTester::relativeVelocity)
        .def_property_readonly("relative_position", &LawTester::relativePosition)
        .def_property_readonly("omega_i", &LawTester::omegaI)
        .def_property_readonly("omega_j", &LawTester::omegaJ);

    bindScene(m);
}

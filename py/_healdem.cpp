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
#include "Fields.hpp"
#include "../pkg/dem/HealMat.hpp"
#include "../pkg/dem/Ip2_HealMat_HealMat_HealPhys.hpp"
#include "../pkg/dem/LawTester.hpp"

namespace py = pybind11;
using namespace healdem;
using healdem::py_convert::column;
using healdem::py_convert::rows3;

namespace {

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
HealMat(kc=0.5, mu=0.0): construction sets every given parameter, then validates them together.)doc");
    mat.def(py_fields::init<HealMat>("HealMat"));
    py_fields::bind<HealMat>(mat, "HealMat");

    py::enum_<WallMode>(m, "WallMode").value("FIXED", WallMode::Fixed).value("PRESSURE", WallMode::Pressure)
        .value("MOTION", WallMode::Motion);
    auto wall = py::class_<Wall>(m, "Wall", R"doc(
Axis-aligned planar wall. Wall(axis=2, side=-1, position=0.0, velocity=0.0, mu=0.0, kc=0.0):
axis 0, 1, 2 (x, y, z); side -1 for the minus wall (pushes towards +axis), +1 for the plus wall;
position [mm] and velocity [mm/µs] along axis; mu: wall friction; kc: wall adhesion [mg/µs²],
used unmixed as the contact's k'c.)doc");
    wall.def(py_fields::init<Wall>("Wall"));
    py_fields::bind<Wall>(wall, "Wall");
    wall.def_property_readonly("name", &Wall::name, "'x-', 'x+', ..., 'z+'");
    wall.def_property_readonly("inward_normal", &Wall::inwardNormal, "unit normal into the sample [-]");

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

// Python bindings of the many-particle engine: Scene, walls and schedules, the engines, state
// files and time-step guidance. Particle arrays are numpy views into the C++ storage (no copy);
// each keeps the memory it shows alive (Scene::viewAnchor), so no view can reach freed memory.
// Contact arrays, which every neighbour-list rebuild replaces, are read-only copies.
#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "Convert.hpp"
#include "Fields.hpp"
#include "../pkg/common/Collider.hpp"
#include "../pkg/core/Validate.hpp"
#include "../pkg/common/ForceResetter.hpp"
#include "../pkg/common/NewtonIntegrator.hpp"
#include "../pkg/common/Recorder.hpp"
#include "../pkg/core/Scene.hpp"
#include "../pkg/core/StateFile.hpp"
#include "../pkg/dem/BackgroundDamping.hpp"
#include "../pkg/dem/ContactTable.hpp"
#include "../pkg/dem/EnergyTracker.hpp"
#include "../pkg/dem/HealingEngine.hpp"
#include "../pkg/dem/NetworkBound.hpp"
#include "../pkg/dem/InteractionLoop.hpp"
#include "../pkg/dem/Ip2_HealMat_HealMat_HealPhys.hpp"
#include "../pkg/dem/Law2_ScGeom_HealPhys_Luding.hpp"
#include "../pkg/core/TimeStep.hpp"
#include "../pkg/dem/WallController.hpp"

namespace py = pybind11;
using namespace healdem;
using healdem::py_convert::column;
using healdem::py_convert::rows3;

namespace {

// What a particle view holds on to: the scene, whose arrays it shows, and the scene's view anchor,
// which takes those arrays over when the scene goes on with copies (add_spheres).
struct ViewOwner {
    std::shared_ptr<Scene> scene;
    std::shared_ptr<Particles> anchor;
};
py::capsule viewOwner(const py::object& self) {
    auto scene = self.cast<std::shared_ptr<Scene>>();
    return py::capsule(new ViewOwner{scene, scene->viewAnchor()},
                       [](void* o) { delete static_cast<ViewOwner*>(o); });
}

// A numpy view of one particle array, (N,3) for vectors, (N,) for scalars.
py::array view3(const py::object& self, std::vector<Vector3r> Particles::*array) {
    std::vector<Vector3r>& v = self.cast<Scene&>().particles.*array;
    return py::array_t<Real>({static_cast<py::ssize_t>(v.size()), py::ssize_t(3)},
                             {py::ssize_t(3 * sizeof(Real)), py::ssize_t(sizeof(Real))},
                             v.empty() ? nullptr : v[0].data(), viewOwner(self));
}
template <class T>
py::array view1(const py::object& self, std::vector<T> Particles::*array) {
    std::vector<T>& v = self.cast<Scene&>().particles.*array;
    return py::array_t<T>({static_cast<py::ssize_t>(v.size())}, {py::ssize_t(sizeof(T))}, v.data(), viewOwner(self));
}

// A read-only copy (the contact arrays: a snapshot of the list at the time of access).
template <class A>
A frozen(A a) {
    a.attr("setflags")(py::arg("write") = false);
    return a;
}

// The engine list from any Python iterable, with a clear message for what is not a healdem engine.
std::vector<std::shared_ptr<Engine>> engineList(const py::iterable& items) {
    std::vector<std::shared_ptr<Engine>> out;
    std::size_t k = 0;
    for (const py::handle item : items) {
        if (!py::isinstance<Engine>(item)) {
            const py::object type = py::type::of(item);
            const std::string module = py::str(type.attr("__module__")), name = py::str(type.attr("__name__"));
            std::string what = "a " + module + "." + name;
            if (module.rfind("yade", 0) == 0) what += ", a YADE engine: it belongs in YADE's O.engines";
            throw py::type_error("scene.engines: item " + std::to_string(k) + " is " + what +
                                 "; a healdem scene runs healdem engines (healdem.ForceResetter(), "
                                 "healdem.Collider(), healdem.InteractionLoop(), ...)");
        }
        out.push_back(item.cast<std::shared_ptr<Engine>>());
        ++k;
    }
    return out;
}

std::string sceneRepr(const Scene& s) {
    std::ostringstream r;
    r.precision(6);
    r << "Scene(n=" << s.particles.size() << ", contacts=" << s.contacts.touching() << ", ";
    if (s.cell.enabled) {
        r << "periodic cell " << s.cell.size[0] << " x " << s.cell.size[1] << " x " << s.cell.size[2] << " mm";
    } else {
        r << "walls=" << s.walls.size();
        if (s.walls.size() == 6)
            r << " (box " << s.boxLength(0) << " x " << s.boxLength(1) << " x " << s.boxLength(2) << " mm)";
    }
    r << ", time=" << s.time << " µs, step=" << s.step << ", dt=" << s.dt << " µs, threads=" << s.threads << ")";
    return r.str();
}

// A path argument as Python's file functions take it (str, bytes or os.PathLike), its TypeError
// for anything else.
std::string fsPath(const py::object& path) {
    const py::module_ os = py::module_::import("os");
    return os.attr("fsdecode")(os.attr("fspath")(path)).cast<std::string>();
}

py::dict timeStepDict(const TimeStepInfo& t) {
    py::dict d;
    d["tc"] = t.tc;
    d["dt_stable"] = t.dtStable;
    d["dt_recommended"] = t.dtRecommended;
    d["recommended_by"] = t.recommendedBy;
    d["relax_time"] = t.relaxTime;
    d["stiffest"] = t.stiffest;
    d["growth_time"] = t.growthTime;
    d["steepest"] = t.steepest;
    py::list branches;
    static const char* kinds[] = {"normal", "tangential", "damping", "adhesive"};
    for (const Oscillator& o : t.branches)
        branches.append(py::dict(py::arg("what") = o.what, py::arg("kind") = kinds[static_cast<int>(o.kind)],
                                 py::arg("k") = o.k, py::arg("m12") = o.m12, py::arg("gamma") = o.gamma));
    d["branches"] = branches;
    return d;
}

py::dict effectsDict(const Effects& fx) {
    py::dict d;
    d["adhesion"] = fx.adhesion;
    d["pair_adhesion"] = fx.pairAdhesion;
    d["friction"] = fx.friction;
    d["normal_viscosity"] = fx.normalViscosity;
    d["tangential_viscosity"] = fx.tangentialViscosity;
    d["background_damping"] = fx.backgroundDamping;
    d["rotation"] = fx.rotation;
    return d;
}

void printMessage(const std::string& m) { py::print(m, py::arg("flush") = true); }

}  // namespace

void bindScene(py::module_& m) {
    auto schedule = py::class_<Schedule>(m, "Schedule", R"doc(
A scalar function of simulated time evaluated in C++ (a wall's pressure or position).
Build with the static constructors; call it with a time to evaluate.)doc");
    schedule.def_static("constant", &Schedule::constant, py::arg("value"))
        .def_static("cosine_ramp", &Schedule::cosineRamp, py::arg("start"), py::arg("end"), py::arg("t0"),
                    py::arg("duration"),
                    "start before t0, end after t0+duration, half cosine between: the paper's smooth rise "
                    "and its co-sinusoidal release p0 + (ps - p0)(1 + cos(pi t/t0))/2")
        .def_static("cosine", &Schedule::cosine, py::arg("base"), py::arg("amplitude"), py::arg("period"),
                    py::arg("t0") = 0.0, "base + amplitude/2 (1 - cos(2 pi (t - t0)/period)) for t >= t0")
        .def_static("linear", &Schedule::linear, py::arg("start"), py::arg("rate"), py::arg("t0") = 0.0)
        .def_static(
            "table",
            [](const std::vector<Real>& t, const std::vector<Real>& v) { return Schedule::table(t, v); },
            py::arg("times"), py::arg("values"), "piecewise linear through (times, values), constant outside")
        .def("__call__", [](const Schedule& s, Real t) { return s(t); });
    py::enum_<Schedule::Kind>(m, "ScheduleKind")
        .value("CONSTANT", Schedule::Kind::Constant)
        .value("COSINE_RAMP", Schedule::Kind::CosineRamp)
        .value("COSINE", Schedule::Kind::Cosine)
        .value("LINEAR", Schedule::Kind::Linear)
        .value("TABLE", Schedule::Kind::Table);
    py_fields::bind<Schedule>(schedule, "Schedule");
    // Which fields mean something depends on the kind: the repr says the function.
    schedule.def("__repr__", [](const Schedule& s) { return "Schedule(" + s.describe() + ")"; }, py::prepend());

    // Wall modes (the Wall class itself is bound with the contact law).
    auto wall = py::class_<Wall>(py::reinterpret_borrow<py::object>(m.attr("Wall")));
    wall.def("fix", [](Wall& w) { w.mode = WallMode::Fixed; w.velocity = 0; }, "hold the wall where it is")
        .def(
            "set_pressure",
            [](Wall& w, const Schedule& p, Real mass) {
                Wall copy = w;
                copy.mode = WallMode::Pressure;
                copy.pressure = p;
                copy.mass = mass;
                copy.validate();
                w = copy;
            },
            py::arg("pressure"), py::arg("mass") = 0.0,
            "pressure-controlled: pushed inward by p(t) A [1e9 Pa x mm^2]; mass [mg], 0: one layer of particles")
        .def(
            "set_motion",
            [](Wall& w, const Schedule& x) {
                Wall copy = w;
                copy.mode = WallMode::Motion;
                copy.motion = x;
                copy.validate();
                w = copy;
            },
            py::arg("position"), "prescribed position x(t) [mm]")
        .def_readonly("pressure", &Wall::pressure, "pressure mode: p(t) [1e9 Pa] pushing the wall into the sample")
        .def_readonly("motion", &Wall::motion, "motion mode: the position x(t) [mm]")
        .def_property_readonly("stress", &Wall::stress, "load/area, compressive positive [1e9 Pa]");

    py::class_<Engine, std::shared_ptr<Engine>>(m, "Engine", "Base of every engine of Scene.engines.")
        .def_property_readonly("name", &Engine::name, "the engine's type name (as in state files)")
        .def("__repr__", [](const Engine& e) { return e.name() + "()"; });
    py::class_<ForceResetter, Engine, std::shared_ptr<ForceResetter>>(m, "ForceResetter").def(py::init<>());
    py::class_<NewtonIntegrator, Engine, std::shared_ptr<NewtonIntegrator>>(m, "NewtonIntegrator",
                                                                            "Leapfrog; rotation only if torques can arise.")
        .def(py::init<>());
    py::class_<WallController, Engine, std::shared_ptr<WallController>>(m, "WallController",
                                                                        "Moves the walls by their modes.")
        .def(py::init<>());
    auto collider = py::class_<Collider, Engine, std::shared_ptr<Collider>>(m, "Collider", R"doc(
Linked cells + Verlet list: Collider(skin=0.0, rebuild_every=0). The list is rebuilt when a
particle moved more than skin/2; rebuild_every > 0 forces a rebuild every that many steps.)doc");
    collider.def(py_fields::init<Collider>("Collider"));
    py_fields::bind<Collider>(collider, "Collider");
    collider.def_property_readonly("rebuilds", &Collider::rebuilds, "neighbour-list builds so far [-]")
        .def_property_readonly("reorders", &Collider::reorders, "spatial orders made afresh so far [-]");
    auto damping = py::class_<BackgroundDamping, Engine, std::shared_ptr<BackgroundDamping>>(
        m, "BackgroundDamping", "f -= gamma_b v; q -= gamma_br a^2 w: BackgroundDamping(gamma_b=2e-4, gamma_br=5e-5)");
    damping.def(py_fields::init<BackgroundDamping>("BackgroundDamping"));
    py_fields::bind<BackgroundDamping>(damping, "BackgroundDamping");
    auto recorder = py::class_<Recorder, Engine, std::shared_ptr<Recorder>>(m, "Recorder", R"doc(
Recorder(interval=100, energy=False): every `interval` steps one row: t, step,
<wall>_position/_load/_stress/_contacts, strain_x/y/z, box_x/y/z, ekin_trans, ekin_rot, contacts,
coordination, volume_fraction; with energy=True also the EnergyTracker's columns (e_reference,
work_walls, e_elastic, d_dashpot_n, d_dashpot_t, d_damping, d_plastic, d_friction, e_healing,
energy_residual), the tracker coming before it in the engine list.
table(): dict of numpy arrays.)doc");
    recorder.def(py_fields::init<Recorder>("Recorder"));
    py_fields::bind<Recorder>(recorder, "Recorder");
    recorder.def("record", &Recorder::record, py::arg("scene"), "add one row now")
        .def("clear", &Recorder::clear, "drop every row (and the columns, made again at the next start)")
        .def("table", [](const Recorder& r) {
            py::dict d;
            for (std::size_t c = 0; c < r.columns().size(); ++c) {
                const std::string& name = r.columns()[c];
                const std::vector<Real>& col = r.data()[c];
                if (Recorder::integerColumn(name))
                    d[py::str(name)] = py::array_t<std::int64_t>(column(col));
                else
                    d[py::str(name)] = column(col);
            }
            return d;
        }, "every column as a numpy array (counts as int64), by name");

    auto healing = py::class_<HealingEngine, Engine, std::shared_ptr<HealingEngine>>(m, "HealingEngine", R"doc(
Local self-healing (Herbst & Luding 2008 Sect. 4): HealingEngine(alpha=0.9, tau_d=0.004, k_sh=5.0).
Every tau_d [µs] of simulated time (0: every step) each particle-particle contact with
f_n <= -alpha k'c delta that is separating (delta_dot < 0) gives both particles kc = k_sh, once;
f_n, delta and delta_dot are those the contact law computed in that step. preemptive=True: every
particle starts with kc = k_sh, no detection. Goes after the InteractionLoop.)doc");
    healing.def(py_fields::init<HealingEngine>("HealingEngine"));
    py_fields::bind<HealingEngine>(healing, "HealingEngine");
    healing.def("interval", &HealingEngine::interval, py::arg("scene"),
                "steps between sweeps, ceil(tau_d/dt) (1 for tau_d = 0) [steps]");

    auto energy = py::class_<EnergyTracker, Engine, std::shared_ptr<EnergyTracker>>(m, "EnergyTracker", R"doc(
Where the energy goes (YADE's O.trackEnergy): EnergyTracker(), after the NewtonIntegrator. Every
step it accumulates the work of the walls, the dissipation of the dashpots, background damping,
plastic hysteresis and sliding, the energy healing puts into the contacts, and keeps the kinetic
and stored energies; energy_residual is what the balance misses (rounding for linear springs,
O(dt^2) at the law's kinks). Energies in mg mm²/µs² (= J). totals(): all of them as a dict;
Recorder(energy=True) records them. While it is in the list the contacts run one at a time (the
same numbers as the vectorised kernel). doc/energy.md.)doc");
    energy.def(py_fields::init<EnergyTracker>("EnergyTracker"));
    py_fields::bind<EnergyTracker>(energy, "EnergyTracker");
    energy.def("totals", [](const EnergyTracker& e) {
        py::dict d;
        EnergyTracker::eachField([&](const FieldInfo& f, auto member) {
            if constexpr (std::is_same_v<std::decay_t<decltype(e.*member)>, Real>) d[py::str(f.name())] = e.*member;
        });
        return d;
    }, "every energy as a dict {name: value [mg mm²/µs²]}, in the order of the fields")
        .def("reset", &EnergyTracker::reset, "every total to 0; tracking begins again at the next step");

    // Functor tags: the interaction loop's dispatch is fixed (one law), the list says which.
    py::class_<Ig2_Sphere_Sphere_ScGeom>(m, "Ig2_Sphere_Sphere_ScGeom").def(py::init<>());
    py::class_<Ig2_Wall_Sphere_ScGeom>(m, "Ig2_Wall_Sphere_ScGeom").def(py::init<>());
    py::class_<Ip2_HealMat_HealMat_HealPhys>(m, "Ip2_HealMat_HealMat_HealPhys").def(py::init<>());
    py::class_<Law2_ScGeom_HealPhys_Luding>(m, "Law2_ScGeom_HealPhys_Luding").def(py::init<>());
    auto loop = py::class_<InteractionLoop, Engine, std::shared_ptr<InteractionLoop>>(m, "InteractionLoop", R"doc(
InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()], [Ip2_HealMat_HealMat_HealPhys()],
[Law2_ScGeom_HealPhys_Luding()], general_kernel=False, adopt_overlaps=False): the functor lists,
then the parameters by keyword.)doc");
    loop.def(py::init([](py::list ig2, py::list ip2, py::list law2, const py::kwargs& kw) {
                 auto has = [](const py::list& l, const char* type) {
                     for (auto o : l)
                         if (py::str(o.get_type().attr("__name__")).cast<std::string>() == type) return true;
                     return false;
                 };
                 auto require = [&](const py::list& l, const char* type, const char* what) {
                     if (!has(l, type))
                         throw py::value_error(std::string("InteractionLoop: ") + what + " must contain " + type + "()");
                 };
                 require(ig2, "Ig2_Sphere_Sphere_ScGeom", "the Ig2 list");
                 require(ip2, "Ip2_HealMat_HealMat_HealPhys", "the Ip2 list");
                 require(law2, "Law2_ScGeom_HealPhys_Luding", "the Law2 list");
                 auto e = std::make_shared<InteractionLoop>();
                 e->wallGeometry = has(ig2, "Ig2_Wall_Sphere_ScGeom");
                 py_fields::assign(*e, "InteractionLoop", py::args(), kw);
                 e->validate();
                 return e;
             }),
             py::arg("ig2") = py::list(py::make_tuple(Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom())),
             py::arg("ip2") = py::list(py::make_tuple(Ip2_HealMat_HealMat_HealPhys())),
             py::arg("law2") = py::list(py::make_tuple(Law2_ScGeom_HealPhys_Luding())));
    py_fields::bind<InteractionLoop>(loop, "InteractionLoop");
    loop.def_property_readonly("kernel", &InteractionLoop::kernelName, "effect set of the kernel in use")
        .def_property_readonly("rebalances", &InteractionLoop::rebalances,
                               "times the threads' shares were checked against their measured speeds [-]");

    py::class_<Scene, std::shared_ptr<Scene>>(m, "Scene", R"doc(
Particles, materials, walls, an optional periodic cell and the engine list.
Units: mm, mg, us. run() executes the engine list in C++.)doc")
        .def(py::init([] {
            auto s = std::make_shared<Scene>();
            s->log = printMessage;
            return s;
        }))
        .def("add_material", [](Scene& s, const HealMat& m) { return s.addMaterial(m); }, py::arg("material"),
             "add a copy of the material (fixed once added); returns its index")
        .def_property_readonly(
            "materials",
            [](const Scene& s) {
                py::list l;
                for (std::size_t k = 0; k < s.materials.size(); ++k) l.append(healMat(s, k));
                return l;
            },
            "the materials (copies: a material is fixed once added)")
        .def(
            "add_spheres",
            [](Scene& s, const py::object& pos, const std::vector<Real>& radii, int material, const py::object& vel) {
                return s.addSpheres(rows3(pos, "positions"), radii, material, rows3(vel, "velocities"));
            },
            py::arg("positions"), py::arg("radii"), py::arg("material") = 0, py::arg("velocities") = py::none(),
            "add spheres (positions (N,3) [mm], radii (N,) [mm], velocities (N,3) [mm/µs]); returns the index of "
            "the first. Views taken before (scene.pos, ...) keep showing the particles as they were and no "
            "longer reach the scene: take them again")
        .def("set_box", &Scene::setBox, py::arg("lo"), py::arg("hi"), py::arg("mu") = 0.0, py::arg("kc") = 0.0,
             "six fixed walls on the faces of [lo, hi] [mm], with friction mu [-] and adhesion kc [mg/µs²]")
        .def("set_periodic", &Scene::setPeriodic, py::arg("size"), "a periodic cell [0, size) [mm], no walls")
        .def_property_readonly("periodic", [](const Scene& s) { return s.cell.enabled; }, "True with a periodic cell")
        .def_property_readonly("cell_size", [](const Scene& s) { return s.cell.size; },
                               "edges of the periodic cell [mm]")
        .def("wall", &Scene::wall, py::arg("name"), py::return_value_policy::reference_internal,
             "the wall 'x-', 'x+', ... 'z+' (a live reference)")
        .def_property_readonly(
            "walls", [](py::object self) {
                Scene& s = self.cast<Scene&>();
                py::list l;
                for (Wall& w : s.walls) l.append(py::cast(&w, py::return_value_policy::reference_internal, self));
                return l;
            }, "every wall (live references)")
        .def("box_length", &Scene::boxLength, py::arg("axis"),
             "box edge along axis 0, 1, 2 [mm]: between the walls, else the periodic length, else 0")
        .def_property(
            "_engines", [](const Scene& s) { return s.engines; },
            [](Scene& s, const py::iterable& items) {
                if (s.running())
                    throw std::logic_error("scene.engines cannot change during a run (from its until callback): stop "
                                           "the run (until returns True), change the list, then run again");
                s.engines = engineList(items);
            },
            "the engine list as a plain list (scene.engines is its live, editable form)")
        .def_property(
            "dt",
            [](Scene& s) {
                if (s.dt > 0 || s.particles.size() == 0) return s.dt;
                if (!s.running()) s.effects = deriveEffects(s);
                return estimateTimeStep(s).dtRecommended;
            },
            [](Scene& s, Real dt) {
                requireDt(dt);
                s.dt = dt;
            },
            "time step Δt [µs], > 0; until set, the recommended dt of the scene as it is (tc/100, "
            "scene.time_step()), fixed when the first run starts; 0 asks for it again. Checked against the "
            "stability bound when a run starts")
        .def_readonly("time", &Scene::time, "simulated time [µs]")
        .def_readonly("step", &Scene::step, "steps run so far [-]")
        .def_property(
            "threads", [](const Scene& s) { return s.threads; },
            [](Scene& s, int n) {
                if (n < 1) invalid("threads", n, ">= 1");
                if (s.running()) throw std::logic_error("scene.threads cannot change during a run");
                s.threads = n;
            },
            "OpenMP threads of a run [-], >= 1 (results are bit-identical for any count)")
        .def_property_readonly("crowded_drops", &Scene::crowdedDrops,
                               "times a run went on with one thread because the machine was crowded [-]")
        .def_readwrite("force_dt", &Scene::forceDt, "run even above the stability bound of dt (warns)")
        .def_property_readonly("n", [](const Scene& s) { return s.particles.size(); }, "number of particles [-]")
        .def_property_readonly("pos", [](py::object self) { return view3(self, &Particles::pos); },
                               "centres (N,3) [mm], never wrapped into a periodic cell (a view)")
        .def_property_readonly("vel", [](py::object self) { return view3(self, &Particles::vel); },
                               "velocities (N,3) [mm/µs], at the leapfrog half step (a view)")
        .def_property_readonly("angvel", [](py::object self) { return view3(self, &Particles::angVel); },
                               "angular velocities (N,3) [1/µs] (a view)")
        .def_property_readonly("force", [](py::object self) { return view3(self, &Particles::force); },
                               "total forces (N,3) of the last step [1e3 N] (a view)")
        .def_property_readonly("torque", [](py::object self) { return view3(self, &Particles::torque); },
                               "total torques (N,3) of the last step [1e3 N mm] (a view)")
        .def_property_readonly("radius", [](py::object self) { return view1(self, &Particles::radius); },
                               "radii (N,) [mm] (a view; fixed while a run lasts)")
        .def_property_readonly("mass", [](py::object self) { return view1(self, &Particles::mass); },
                               "masses (N,) [mg] (a view; fixed while a run lasts)")
        .def_property_readonly("kc", [](py::object self) { return view1(self, &Particles::kc); },
                               "current adhesion stiffness of each particle (N,) [mg/µs²] (a view)")
        .def_property_readonly("healed", [](py::object self) { return view1(self, &Particles::healed); },
                               "1 for a healed particle (N,) [-] (a view)")
        .def_property_readonly("material", [](py::object self) { return view1(self, &Particles::material); },
                               "material index of each particle (N,) [-] (a view; fixed while a run lasts)")
        .def_property_readonly("contact_pairs",
                               [](const Scene& s) {
                                   py::array_t<std::int32_t> a({static_cast<py::ssize_t>(s.contacts.size()), py::ssize_t(2)});
                                   auto w = a.mutable_unchecked<2>();
                                   for (std::size_t k = 0; k < s.contacts.size(); ++k) {
                                       w(k, 0) = s.contacts.pairs[k].i;
                                       w(k, 1) = s.contacts.pairs[k].j;
                                   }
                                   return frozen(a);
                               },
                               "candidate pairs (M,2) (i, j) of the neighbour list [-] (a read-only copy)")
        .def_property_readonly(
            "contact_delta_max",
            [](const Scene& s) {
                return frozen(column(s.contacts.deltaMax));
            },
            "δmax of each candidate pair (M,) [mm], 0 when not touching (a read-only copy)")
        .def_property_readonly("contact_xi", [](const Scene& s) { return frozen(column(s.contacts.xi)); },
                               "tangential springs ξ (M,3) [mm]; (0,3) when the scene keeps no tangential history "
                               "(a read-only copy)")
        .def_property_readonly("n_contacts", [](const Scene& s) { return s.contacts.touching(); },
                               "touching particle pairs after the last step [-]")
        .def(
            "_run",
            [](Scene& s, long steps, py::object poll, long checkEvery) {
                std::function<bool()> f = [&]() {
                    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
                    return !poll.is_none() && poll().cast<bool>();
                };
                s.run(steps, f, checkEvery);
            },
            py::arg("steps"), py::arg("poll") = py::none(), py::arg("check_every") = 1000)
        .def("start", [](Scene& s) {
            if (s.running()) throw std::logic_error("Scene.start called during a run (from its until callback)");
            s.start();
        }, "validate and prepare a run without stepping")
        .def("active_effects", [](const Scene& s) { return effectsDict(s.effects); },
             "effects found when the last run started")
        .def_readonly("messages", &Scene::messages, "what the last run start said (effects line, warnings)")
        .def_readwrite("log", &Scene::log, "called with each message of a run start (default: print); None: silent")
        .def(
            "healed_fractions",
            [](const Scene& s) {
                const HealedFractions f = healedFractions(s);
                py::dict d;
                d["one"] = f.one;
                d["two"] = f.two;
                d["contacts"] = f.contacts;
                return d;
            },
            "of the touching particle-particle contacts, the fractions with at least one healed partner "
            "('one', the paper's xi) and with both ('two'), and their number ('contacts')")
        .def("__repr__", &sceneRepr)
        .def("contact_forces", [](const Scene& s) {
            const std::vector<ContactRow> rows = contactTable(s);
            const py::ssize_t m = static_cast<py::ssize_t>(rows.size());
            py::array_t<std::int32_t> i(m), j(m), branch(m), healed(m);
            py::array_t<bool> slip(m);
            py::array_t<Real> normal({m, py::ssize_t(3)}), ft({m, py::ssize_t(3)});
            std::vector<py::array_t<Real>> scalars;
            for (int a = 0; a < 8; ++a) scalars.emplace_back(m);
            for (py::ssize_t k = 0; k < m; ++k) {
                const ContactRow& r = rows[k];
                i.mutable_at(k) = r.i, j.mutable_at(k) = r.j, branch.mutable_at(k) = r.branch, slip.mutable_at(k) = r.slip;
                healed.mutable_at(k) = s.particles.healed[r.i] + (r.j >= 0 ? s.particles.healed[r.j] : 0);
                for (int a = 0; a < 3; ++a) normal.mutable_at(k, a) = r.normal[a], ft.mutable_at(k, a) = r.ft[a];
                const Real v[] = {r.delta, r.deltaDot, r.deltaMax, r.kc, r.fHys, r.fn, r.eNormal, r.eTangential};
                for (int a = 0; a < 8; ++a) scalars[a].mutable_at(k) = v[a];
            }
            py::dict d;
            d["i"] = i, d["j"] = j, d["normal"] = normal;
            const char* names[] = {"delta", "delta_dot", "delta_max", "kc", "f_hys", "fn", "e_normal", "e_tangential"};
            for (int a = 0; a < 8; ++a) d[names[a]] = scalars[a];
            d["ft"] = ft, d["branch"] = branch, d["slip"] = slip, d["healed"] = healed;
            return d;
        }, R"doc(The touching contacts' forces and stored energies for the state as it is (numpy arrays, one
row per contact: pandas.DataFrame-ready but for the (M, 3) ones): the law evaluated at the current
positions, half-step velocities and history, as the next step's InteractionLoop will, without
changing the history. i, j: the particles (i < j), or j = -1 - w for wall w (scene.walls order);
normal (M, 3) from j to i; delta [mm]; delta_dot [mm/µs]; delta_max [mm] (after this
evaluation); kc: the contact's k'c [mg/µs²]; f_hys: the elasto-plastic-adhesive force; fn: the
total normal force on i along the normal (with the dashpot) [mg mm/µs² = 1e3 N]; ft (M, 3): the
tangential force on i; branch: 1 loading, 2 un/reloading, 3 limit, 4 adhesive; slip: at the
Coulomb limit; e_normal: the energy stored in the normal spring (the work it returns when the
contact opens slowly; negative on an adhesive contact), e_tangential: kt |xi|²/2 [mg mm²/µs²];
healed: how many of the contact's particles are healed (0, 1 or 2; a wall counts as not healed).)doc")
        .def("network_bound", [](const Scene& s) {
            const std::vector<Spring> springs = networkSprings(s);
            py::dict d;
            d["dt_network"] = networkTimeStep(springs, s.particles.mass);
            d["dt_gershgorin"] = gershgorinTimeStep(springs, s.particles.mass);
            d["contacts"] = springs.size();
            return d;
        }, R"doc(The stability bound of the contact network as it is now, as a run checks it (at its start and
at each new contact list; doc/stability.md): dt_network = 2/omega_max [µs] of the undamped
translational springs (k2 along the normal, kt across where there is friction; walls fixed) by
power iteration, dt_gershgorin the cheap bound below it that the run tries first, and the number
of touching contacts. healdem.measure.network_time_step is the same by numpy.)doc")
        .def("time_step", [](Scene& s) {
            if (!s.running()) s.effects = deriveEffects(s);  // inside a run its effects stand
            return timeStepDict(estimateTimeStep(s));
        }, "tc, the stability bound and the recommended dt from the stiffest reachable branch")
        .def("save", [](const Scene& s, const py::object& path) { saveState(s, fsPath(path)); }, py::arg("path"),
             "write the complete state, atomically (path: str or os.PathLike)")
        .def_static(
            "load",
            [](const py::object& path) {
                std::shared_ptr<Scene> s = loadState(fsPath(path));
                s->log = printMessage;
                return s;
            },
            py::arg("path"), "read a state file written by save()");

    m.attr("STATE_FORMAT_VERSION") = kStateFormatVersion;
    py::register_exception<UnstableRunError>(m, "UnstableRunError", PyExc_RuntimeError);
}

// saveState / loadState: the Scene as a state file (field list: doc/state-format.md).
#include <stdexcept>

#include "FieldState.hpp"
#include "Scene.hpp"
#include "StateFile.hpp"

namespace healdem {

namespace {

// Format 1 (before the field tables) stored some parameters positionally.
Schedule loadScheduleV1(StateReader& r, const std::string& pre) {
    Schedule s;
    const auto kind = r.integer(pre + ".kind");
    if (kind < 0 || kind > static_cast<std::int64_t>(Schedule::Kind::Table)) r.fail(pre + ": unknown schedule kind");
    s.kind = static_cast<Schedule::Kind>(kind);
    const auto p = r.reals(pre + ".params");
    if (p.size() != 6) r.fail(pre + ".params: expected 6 numbers");
    s.v0 = p[0], s.v1 = p[1], s.t0 = p[2], s.duration = p[3], s.amplitude = p[4], s.rate = p[5];
    s.times = r.reals(pre + ".times");
    s.values = r.reals(pre + ".values");
    return s;
}

Schedule loadSchedule(StateReader& r, const std::string& pre) {
    if (r.version() == 1) return loadScheduleV1(r, pre);
    Schedule s;
    loadFields(r, pre, s);
    return s;
}

std::shared_ptr<Material> loadMaterial(StateReader& r) {
    const std::string kind = r.version() == 1 ? "HealMat" : r.text("material.kind");  // format 1 had HealMat only
    auto m = makeMaterial(kind);
    if (!m) r.fail("unknown material kind '" + kind + "'");
    m->load(r);
    return m;
}

Wall loadWallV1(StateReader& r) {
    Wall wl;
    const auto ints = r.integers("wall.ints");
    const auto reals = r.reals("wall.reals");
    if (ints.size() != 4 || reals.size() != 8) r.fail("wall: bad field sizes");
    if (ints[0] < 0 || ints[0] > 2 || (ints[1] != -1 && ints[1] != 1)) r.fail("wall: bad axis or side");
    wl.axis = static_cast<int>(ints[0]), wl.side = static_cast<int>(ints[1]);
    if (ints[2] < 0 || ints[2] > 2) r.fail("wall: unknown mode");
    wl.mode = static_cast<WallMode>(ints[2]);
    wl.contacts = static_cast<int>(ints[3]);
    wl.position = reals[0], wl.velocity = reals[1], wl.mu = reals[2], wl.kc = reals[3];
    wl.mass = reals[4], wl.load = reals[5], wl.area = reals[6], wl.loadPosition = reals[7];
    return wl;
}

template <class T>
std::vector<std::int64_t> widen(const std::vector<T>& v) {
    return std::vector<std::int64_t>(v.begin(), v.end());
}

}  // namespace

void saveState(const Scene& s, const std::string& path) {
    StateWriter w;
    w.text("healdem.version", HEALDEM_VERSION);
    w.real("scene.dt", s.dt);
    w.real("scene.time", s.time);
    w.integer("scene.step", s.step);
    w.integer("scene.threads", s.threads);
    w.integer("scene.force_dt", s.forceDt);
    w.integer("cell.enabled", s.cell.enabled);
    w.reals("cell.size", s.cell.size.data(), 3);
    w.reals("scene.box_at_forces", s.boxAtForces.data(), 3);

    w.integer("materials.count", static_cast<std::int64_t>(s.materials.size()));
    for (const auto& m : s.materials) {
        w.text("material.kind", m->kind());
        m->save(w);
    }

    const Particles& p = s.particles;
    w.integer("particles.count", static_cast<std::int64_t>(p.size()));
    w.vectors("particles.pos", p.pos);
    w.vectors("particles.vel", p.vel);
    w.vectors("particles.angvel", p.angVel);
    w.vectors("particles.force", p.force);
    w.vectors("particles.torque", p.torque);
    w.reals("particles.radius", p.radius);
    w.reals("particles.mass", p.mass);
    w.reals("particles.kc", p.kc);
    w.bytes("particles.healed", p.healed.data(), p.healed.size());
    w.integers("particles.material", widen(p.material));

    w.integer("walls.count", static_cast<std::int64_t>(s.walls.size()));
    for (std::size_t k = 0; k < s.walls.size(); ++k) {
        const Wall& wl = s.walls[k];
        saveFields(w, "wall", wl);
        saveFields(w, "wall.pressure", wl.pressure);
        saveFields(w, "wall.motion", wl.motion);
        w.reals("wall.history.delta_max", s.wallContacts[k].deltaMax);
        w.vectors("wall.history.xi", s.wallContacts[k].xi);
    }

    const ContactStore& c = s.contacts;
    std::vector<std::int64_t> pairs;
    pairs.reserve(5 * c.size());
    for (std::size_t k = 0; k < c.size(); ++k)
        pairs.insert(pairs.end(), {c.pairs[k].i, c.pairs[k].j, c.shift[k].s[0], c.shift[k].s[1], c.shift[k].s[2]});
    w.integer("contacts.tangential", c.tangential);
    w.integers("contacts.pairs", pairs);
    w.reals("contacts.delta_max", c.deltaMax);
    w.vectors("contacts.xi", c.xi);

    w.integer("engines.count", static_cast<std::int64_t>(s.engines.size()));
    for (const auto& e : s.engines) {
        w.text("engine", e->name());
        e->save(w);
    }
    // Inside a run (a checkpoint from the until callback) the state is the run's own.
    w.integer("scene.settled", static_cast<std::int64_t>(s.running() ? s.placement() : s.settled));  // optional
    w.writeFile(path);
}

std::unique_ptr<Scene> loadState(const std::string& path) {
    StateReader r(path);
    auto sp = std::make_unique<Scene>();
    Scene& s = *sp;
    r.text("healdem.version");
    s.dt = r.real("scene.dt");
    s.time = r.real("scene.time");
    s.step = r.integer("scene.step");
    s.threads = static_cast<int>(r.integer("scene.threads"));
    s.forceDt = r.integer("scene.force_dt") != 0;
    s.cell.enabled = r.integer("cell.enabled") != 0;
    const auto cell = r.reals("cell.size");
    const auto box = r.reals("scene.box_at_forces");
    if (cell.size() != 3 || box.size() != 3) r.fail("cell.size and scene.box_at_forces need 3 numbers");
    s.cell.size = Vector3r(cell[0], cell[1], cell[2]);
    s.boxAtForces = Vector3r(box[0], box[1], box[2]);

    const auto nMat = r.integer("materials.count");
    for (std::int64_t k = 0; k < nMat; ++k) s.materials.push_back(loadMaterial(r));

    const auto n = static_cast<std::size_t>(r.integer("particles.count"));
    Particles& p = s.particles;
    p.pos = r.vectors("particles.pos");
    p.vel = r.vectors("particles.vel");
    p.angVel = r.vectors("particles.angvel");
    p.force = r.vectors("particles.force");
    p.torque = r.vectors("particles.torque");
    p.radius = r.reals("particles.radius");
    p.mass = r.reals("particles.mass");
    p.kc = r.reals("particles.kc");
    p.healed = r.bytes("particles.healed");
    const auto mat = r.integers("particles.material");
    for (std::int64_t m : mat)
        if (m < 0 || m >= nMat) r.fail("particles.material: an index beyond the materials");
    p.material.assign(mat.begin(), mat.end());
    for (std::size_t size : {p.pos.size(), p.vel.size(), p.angVel.size(), p.force.size(), p.torque.size(),
                             p.radius.size(), p.mass.size(), p.kc.size(), p.healed.size(), p.material.size()})
        if (size != n) r.fail("particle arrays of unequal length");

    const auto nWalls = r.integer("walls.count");
    for (std::int64_t k = 0; k < nWalls; ++k) {
        Wall wl;
        if (r.version() == 1) {
            wl = loadWallV1(r);
        } else {
            loadFields(r, "wall", wl);
        }
        wl.pressure = loadSchedule(r, "wall.pressure");
        wl.motion = loadSchedule(r, "wall.motion");
        WallContacts wc;
        wc.deltaMax = r.reals("wall.history.delta_max");
        wc.xi = r.vectors("wall.history.xi");
        if ((!wc.deltaMax.empty() && wc.deltaMax.size() != n) || (!wc.xi.empty() && wc.xi.size() != n))
            r.fail("wall " + wl.name() + ": contact history does not match the particles");
        s.walls.push_back(wl);
        s.wallContacts.push_back(wc);
    }

    ContactStore& c = s.contacts;
    c.tangential = r.integer("contacts.tangential") != 0;
    const auto pairs = r.integers("contacts.pairs");
    if (pairs.size() % 5) r.fail("contacts.pairs: expected 5 integers per pair");
    for (std::size_t k = 0; k < pairs.size(); k += 5) {
        const Pair pr{static_cast<std::int32_t>(pairs[k]), static_cast<std::int32_t>(pairs[k + 1])};
        if (pr.i < 0 || pr.j <= pr.i || static_cast<std::size_t>(pr.j) >= n) r.fail("contacts.pairs: bad pair indices");
        if (!c.pairs.empty() && !(c.pairs.back() < pr)) r.fail("contacts.pairs: not sorted by (i, j)");
        c.pairs.push_back(pr);
        c.shift.push_back({{static_cast<std::int32_t>(pairs[k + 2]), static_cast<std::int32_t>(pairs[k + 3]),
                            static_cast<std::int32_t>(pairs[k + 4])}});
    }
    c.deltaMax = r.reals("contacts.delta_max");
    c.xi = r.vectors("contacts.xi");
    if (c.deltaMax.size() != c.pairs.size() || (c.tangential && c.xi.size() != c.pairs.size()))
        r.fail("contact history does not match the pair list");
    c.version = 1;

    const auto nEngines = r.integer("engines.count");
    for (std::int64_t k = 0; k < nEngines; ++k) {
        const std::string name = r.text("engine");
        auto e = makeEngine(name);
        if (!e) r.fail("unknown engine '" + name + "'");
        e->load(r);
        s.engines.push_back(e);
    }
    if (r.next("scene.settled")) s.settled = static_cast<std::uint64_t>(r.integer("scene.settled"));
    r.expectEnd();
    // Only the structure is checked here (indices, axes, lengths: what later calls index by).
    // The physics is not: the state of a run stopped as unstable must load for inspection; every
    // run validates the scene when it starts.
    return sp;
}

}  // namespace healdem

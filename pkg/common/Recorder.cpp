#include "Recorder.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "../core/FieldState.hpp"
#include "../core/Validate.hpp"

namespace healdem {

namespace {
std::string wallLayout(const Scene& s) {
    std::string l;
    for (const Wall& w : s.walls) l += w.name();
    return l + (s.cell.enabled ? "periodic" : "");
}
}  // namespace

void Recorder::define(const Scene& scene) {
    names_ = {"t", "step"};
    for (const Wall& w : scene.walls)
        for (const char* q : {"position", "load", "stress", "contacts"}) names_.push_back(w.name() + "_" + q);
    for (const char* q : {"strain_x", "strain_y", "strain_z", "box_x", "box_y", "box_z", "ekin_trans", "ekin_rot",
                          "contacts", "coordination", "volume_fraction"})
        names_.push_back(q);
    if (energy)
        for (const std::string& c : energySource(scene)->recordColumns()) names_.push_back(c);
    data_.assign(names_.size(), {});
    layout_ = wallLayout(scene);
}

void Recorder::start(Scene& scene) {
    validate();
    if (energy) {
        const Engine* source = energySource(scene);
        const auto here = std::find_if(scene.engines.begin(), scene.engines.end(), [&](const auto& e) { return e.get() == this; });
        const auto there = std::find_if(scene.engines.begin(), scene.engines.end(), [&](const auto& e) { return e.get() == source; });
        if (here != scene.engines.end() && here < there)
            throw std::invalid_argument("engine order: Recorder(energy=True) must come after the EnergyTracker (it would "
                                        "record the energies of the step before)");
    }
    matchColumns(scene);
}

const Engine* Recorder::energySource(const Scene& scene) const {
    for (const auto& e : scene.engines)
        if (e->name() == "EnergyTracker") return e.get();
    throw std::invalid_argument("Recorder(energy=True): the engine list has no EnergyTracker; add "
                                "healdem.EnergyTracker() after the NewtonIntegrator");
}

void Recorder::matchColumns(const Scene& scene) {
    if (names_.empty()) {
        define(scene);
    } else if (layout_ != wallLayout(scene)) {
        throw std::invalid_argument("Recorder: the scene's walls changed since its columns were made (" + layout_ +
                                    " -> " + wallLayout(scene) + "); use a new Recorder or clear() it");
    }
}

void Recorder::clear() {
    names_.clear();
    data_.clear();
    box0_.setZero();
}

void Recorder::action(Scene& scene) {
    if (scene.step % interval == 0) record(scene);
}

void Recorder::record(const Scene& s) {
    matchColumns(s);  // also for a row asked from Python, or after clear() inside a run
    const Particles& p = s.particles;
    const Vector3r box = s.boxAtForces;
    if (data_.empty() || data_[0].empty()) box0_ = box;
    std::vector<Real> row = {s.time, static_cast<Real>(s.step)};
    for (const Wall& w : s.walls) {
        row.push_back(w.loadPosition);
        row.push_back(w.load);
        row.push_back(w.stress());
        row.push_back(w.contacts);
    }
    for (int a = 0; a < 3; ++a) row.push_back(box0_[a] > 0 ? (box0_[a] - box[a]) / box0_[a] : 0);
    for (int a = 0; a < 3; ++a) row.push_back(box[a]);
    Real et = 0, er = 0, volume = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        et += p.mass[i] * p.vel[i].squaredNorm() / 2;
        er += p.inertia(i) * p.angVel[i].squaredNorm() / 2;
        volume += sphereVolume(p.radius[i]);
    }
    const Real contacts = static_cast<Real>(s.contacts.touching());
    const Real boxVolume = box[0] * box[1] * box[2];
    row.push_back(et);
    row.push_back(er);
    row.push_back(contacts);
    row.push_back(2 * contacts / static_cast<Real>(p.size()));
    row.push_back(boxVolume > 0 ? volume / boxVolume : 0);
    if (energy) energySource(s)->recordValues(row);
    if (row.size() != data_.size())  // only a foreign state file could get here
        throw std::runtime_error("Recorder: " + std::to_string(data_.size()) + " columns for rows of " +
                                 std::to_string(row.size()) + " values");
    for (std::size_t c = 0; c < row.size(); ++c) data_[c].push_back(row[c]);
}

void Recorder::save(StateWriter& w) const {
    saveFields(w, "recorder", *this);
    w.text("recorder.layout", layout_);
    w.reals("recorder.box0", box0_.data(), 3);
    w.integer("recorder.columns", static_cast<std::int64_t>(names_.size()));
    for (std::size_t c = 0; c < names_.size(); ++c) {
        w.text("recorder.name", names_[c]);
        w.reals("recorder.data", data_[c]);
    }
}
void Recorder::load(StateReader& r) {
    loadFields(r, "recorder", *this);
    layout_ = r.text("recorder.layout");
    const auto b = r.reals("recorder.box0");
    if (b.size() != 3) r.fail("recorder.box0: expected 3 numbers");
    box0_ = Vector3r(b[0], b[1], b[2]);
    const auto n = r.integer("recorder.columns");
    names_.clear();
    data_.clear();
    for (std::int64_t c = 0; c < n; ++c) {
        names_.push_back(r.text("recorder.name"));
        data_.push_back(r.reals("recorder.data"));
        if (data_.back().size() != data_.front().size()) r.fail("recorder: columns of unequal length");
    }
}

}  // namespace healdem

// Recorder: every `interval` steps, one row of the scene's global state into named columns
// (a pandas-friendly table): t, step, per wall position, load, stress and contacts; strain per
// axis from the box edges; kinetic energies; contacts; coordination number; volume fraction.
// Forces, loads and box are those of the step's force evaluation (time t); kinetic energies use
// the leapfrog half-step velocities.
#pragma once
#include <string>
#include <vector>

#include "../core/Engine.hpp"
#include "../core/Fields.hpp"
#include "../core/Scene.hpp"

namespace healdem {

#define RECORDER_FIELDS(F)                                                                 \
    F(long, interval, 100, "steps", valid::atLeast(1), Param, "steps between rows")        \
    F(bool, energy, false, "", valid::any(), Init,                                         \
      "add the EnergyTracker's columns (work_walls, e_elastic, d_*, e_healing, energy_residual)")

class Recorder : public Engine {
public:
    HEALDEM_FIELDS(Recorder, RECORDER_FIELDS)

    std::string name() const override { return "Recorder"; }
    void start(Scene& scene) override;
    void action(Scene& scene) override;
    void save(StateWriter& w) const override;
    void load(StateReader& r) override;

    void validate() const { checkFields(*this, "Recorder."); }
    const std::vector<std::string>& columns() const { return names_; }
    // Columns that count (step, contacts): integers in tables.
    static bool integerColumn(const std::string& name) {
        return name == "step" || name == "contacts" ||
               (name.size() > 9 && name.compare(name.size() - 9, 9, "_contacts") == 0);
    }
    const std::vector<std::vector<Real>>& data() const { return data_; }
    void clear();
    void record(const Scene& scene);  // one row now

private:
    void define(const Scene& scene);
    const Engine* energySource(const Scene& scene) const;  // the EnergyTracker (energy only)
    void matchColumns(const Scene& scene);  // columns for this scene's walls, made if there are none
    std::vector<std::string> names_;
    std::vector<std::vector<Real>> data_;
    Vector3r box0_ = Vector3r::Zero();  // box edges at the first row: the strain reference
    std::string layout_;                // walls present when the columns were defined
};

}  // namespace healdem

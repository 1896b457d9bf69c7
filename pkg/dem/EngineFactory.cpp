// Every engine type healdem has, by name, with the state-file code of those that have parameters.
#include "../common/Collider.hpp"
#include "../common/ForceResetter.hpp"
#include "../common/NewtonIntegrator.hpp"
#include "../common/Recorder.hpp"
#include "../core/StateFile.hpp"
#include "BackgroundDamping.hpp"
#include "InteractionLoop.hpp"
#include "WallController.hpp"

namespace healdem {

std::shared_ptr<Engine> makeEngine(const std::string& name) {
    if (name == "ForceResetter") return std::make_shared<ForceResetter>();
    if (name == "Collider") return std::make_shared<Collider>();
    if (name == "InteractionLoop") return std::make_shared<InteractionLoop>();
    if (name == "BackgroundDamping") return std::make_shared<BackgroundDamping>();
    if (name == "WallController") return std::make_shared<WallController>();
    if (name == "NewtonIntegrator") return std::make_shared<NewtonIntegrator>();
    if (name == "Recorder") return std::make_shared<Recorder>();
    return nullptr;
}

void Collider::save(StateWriter& w) const {
    w.real("collider.skin", skin);
    w.integer("collider.rebuild_every", rebuildEvery);
    w.vectors("collider.reference_positions", refPos_);
    w.integer("collider.rebuilds", rebuilds_);
    w.integer("collider.since_build", lanes_.empty() ? sinceBuild_ : lanes_[0].since);
}
void Collider::load(StateReader& r) {
    skin = r.real("collider.skin");
    rebuildEvery = r.integer("collider.rebuild_every");
    refPos_ = r.vectors("collider.reference_positions");
    rebuilds_ = r.integer("collider.rebuilds");
    sinceBuild_ = r.integer("collider.since_build");
    builtSkin_ = skin;  // the skin of the saved list (a skin set after its build acts from the next)
    lanes_.clear();
}

void InteractionLoop::save(StateWriter& w) const {
    w.integer("interaction_loop.general_kernel", generalKernel);
    w.integer("interaction_loop.wall_geometry", wallGeometry);
    w.integer("interaction_loop.adopt_overlaps", adoptOverlaps);
}
void InteractionLoop::load(StateReader& r) {
    generalKernel = r.integer("interaction_loop.general_kernel") != 0;
    wallGeometry = r.integer("interaction_loop.wall_geometry") != 0;
    adoptOverlaps = r.integer("interaction_loop.adopt_overlaps") != 0;
}

void BackgroundDamping::save(StateWriter& w) const {
    w.real("background_damping.gamma_b", gammaB);
    w.real("background_damping.gamma_br", gammaBr);
}
void BackgroundDamping::load(StateReader& r) {
    gammaB = r.real("background_damping.gamma_b");
    gammaBr = r.real("background_damping.gamma_br");
}

void Recorder::save(StateWriter& w) const {
    w.integer("recorder.interval", interval);
    w.text("recorder.layout", layout_);
    w.reals("recorder.box0", box0_.data(), 3);
    w.integer("recorder.columns", static_cast<std::int64_t>(names_.size()));
    for (std::size_t c = 0; c < names_.size(); ++c) {
        w.text("recorder.name", names_[c]);
        w.reals("recorder.data", data_[c]);
    }
}
void Recorder::load(StateReader& r) {
    interval = r.integer("recorder.interval");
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

// Every engine and material type healdem has, by name (for state files; each saves and loads
// itself, beside its class).
#include "../common/Collider.hpp"
#include "../common/ForceResetter.hpp"
#include "../common/NewtonIntegrator.hpp"
#include "../common/Recorder.hpp"
#include "BackgroundDamping.hpp"
#include "EnergyTracker.hpp"
#include "HealMat.hpp"
#include "HealingEngine.hpp"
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
    if (name == "HealingEngine") return std::make_shared<HealingEngine>();
    if (name == "EnergyTracker") return std::make_shared<EnergyTracker>();
    return nullptr;
}

std::shared_ptr<Material> makeMaterial(const std::string& kind) {
    if (kind == "HealMat") return std::make_shared<HealMat>();
    return nullptr;
}

}  // namespace healdem

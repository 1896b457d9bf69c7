#include "BackgroundDamping.hpp"

#include <algorithm>

#include "../core/FieldState.hpp"
#include "../core/TimeStep.hpp"

namespace healdem {

void BackgroundDamping::declare(const Scene&, Effects& fx) const {
    fx.backgroundDamping = fx.backgroundDamping || gammaB > 0 || gammaBr > 0;
}

void BackgroundDamping::oscillators(const Scene& scene, std::vector<Oscillator>& b) const {
    const Particles& p = scene.particles;
    Real m1 = TimeStepInfo::kInf, iOverA2 = m1;
    for (std::size_t i = 0; i < p.size(); ++i) {
        m1 = std::min(m1, p.mass[i]);
        iOverA2 = std::min(iOverA2, p.inertia(i) / (p.radius[i] * p.radius[i]));
    }
    b.push_back({"background damping gamma_b, lightest sphere", Oscillator::Kind::Damping, 0, m1, gammaB});
    if (scene.effects.rotation)
        b.push_back({"background damping gamma_br, lightest sphere", Oscillator::Kind::Damping, 0, iOverA2, gammaBr});
}

void BackgroundDamping::save(StateWriter& w) const { saveFields(w, "background_damping", *this); }
void BackgroundDamping::load(StateReader& r) { loadFields(r, "background_damping", *this); }

}  // namespace healdem

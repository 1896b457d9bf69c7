#include "BackgroundDamping.hpp"

#include "../core/StateFile.hpp"

namespace healdem {

void BackgroundDamping::save(StateWriter& w) const {
    w.real("background_damping.gamma_b", gammaB);
    w.real("background_damping.gamma_br", gammaBr);
}
void BackgroundDamping::load(StateReader& r) {
    gammaB = r.real("background_damping.gamma_b");
    gammaBr = r.real("background_damping.gamma_br");
}

}  // namespace healdem

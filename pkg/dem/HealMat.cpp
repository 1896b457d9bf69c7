#include "HealMat.hpp"

#include <stdexcept>

#include "../core/FieldState.hpp"
#include "../core/Scene.hpp"

namespace healdem {

void HealMat::validate() const {
    checkFields(*this, "HealMat.");
    if (!(k1 < k2)) invalid("HealMat.k1", k1, "0 < k1 < k2 (k2 = " + withUnit(k2, "mg/µs²") + ")", "mg/µs²");
}

void HealMat::save(StateWriter& w) const { saveFields(w, "material", *this); }

void HealMat::load(StateReader& r) {
    if (r.version() == 1) return loadFieldsPositional(r, "material", *this);
    loadFields(r, "material", *this);
}

const HealMat& healMat(const Scene& scene, std::size_t m) {
    const auto* mat = dynamic_cast<const HealMat*>(scene.materials.at(m).get());
    if (!mat)
        throw std::invalid_argument("material " + std::to_string(m) + " is a " + scene.materials[m]->kind() +
                                    ": Luding's contact law needs HealMat materials");
    return *mat;
}

}  // namespace healdem

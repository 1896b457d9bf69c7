#include "HealMat.hpp"

#include "../core/Validate.hpp"

namespace healdem {

void HealMat::validate() const {
    requirePositive("density", density, "mg/mm³");
    requirePositive("k1", k1, "mg/µs²");
    requirePositive("k2", k2, "mg/µs²");
    if (!(k1 < k2)) {
        invalid("k1", k1, "0 < k1 < k2 (k2 = " + withUnit(k2, "mg/µs²") + ")", "mg/µs²");
    }
    requireNonNegative("kc", kc, "mg/µs²");
    requireNonNegative("kt", kt, "mg/µs²");
    requireNonNegative("mu", mu);
    requireNonNegative("gamma_n", gamma_n, "mg/µs");
    requireNonNegative("gamma_t", gamma_t, "mg/µs");
    requireFinite("phi_f", phi_f);
    if (!(phi_f > 0 && phi_f < 1)) invalid("phi_f", phi_f, "0 < phi_f < 1");
}

}  // namespace healdem

#include "HealMat.hpp"

#include <sstream>

#include "../core/Validate.hpp"

namespace healdem {

void HealMat::validate() const {
    requirePositive("density", density);
    requirePositive("k1", k1);
    requirePositive("k2", k2);
    if (!(k1 < k2)) {
        std::ostringstream range;
        range.precision(17);
        range << "0 < k1 < k2 (k2 = " << k2 << ")";
        invalid("k1", k1, range.str());
    }
    requireNonNegative("kc", kc);
    requireNonNegative("kt", kt);
    requireNonNegative("mu", mu);
    requireNonNegative("gamma_n", gamma_n);
    requireNonNegative("gamma_t", gamma_t);
    requireFinite("phi_f", phi_f);
    if (!(phi_f > 0 && phi_f < 1)) invalid("phi_f", phi_f, "0 < phi_f < 1");
}

}  // namespace healdem

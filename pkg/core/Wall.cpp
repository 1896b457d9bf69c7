#include "Wall.hpp"

#include "Validate.hpp"

namespace healdem {

void Wall::validate() const {
    if (axis < 0 || axis > 2) invalid("Wall.axis", axis, "0, 1 or 2 (x, y, z)");
    if (side != -1 && side != 1) invalid("Wall.side", side, "-1 (minus wall) or +1 (plus wall)");
    requireFinite("Wall.position", position);
    requireFinite("Wall.velocity", velocity);
    requireNonNegative("Wall.mu", mu);
    requireNonNegative("Wall.kc", kc);
}

}  // namespace healdem

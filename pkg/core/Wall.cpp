#include "Wall.hpp"

#include <stdexcept>

#include "Validate.hpp"

namespace healdem {

void Wall::validate() const {
    if (axis < 0 || axis > 2) invalid("Wall.axis", axis, "0, 1 or 2 (x, y, z)");
    if (side != -1 && side != 1) invalid("Wall.side", side, "-1 (minus wall) or +1 (plus wall)");
    const std::string n = "Wall " + name();
    requireFinite(n + " position", position, "mm");
    requireFinite(n + " velocity", velocity, "mm/µs");
    requireNonNegative(n + " mu", mu);
    requireNonNegative(n + " kc", kc, "mg/µs²");
    requireNonNegative(n + " mass", mass, "mg (0: one layer of particles)");
    if (mode == WallMode::Pressure) pressure.validate(n + " pressure");
    if (mode == WallMode::Motion) motion.validate(n + " motion");
}

void parseWallName(const std::string& name, int& axis, int& side) {
    if (name.size() == 2 && name[0] >= 'x' && name[0] <= 'z' && (name[1] == '-' || name[1] == '+')) {
        axis = name[0] - 'x';
        side = name[1] == '-' ? -1 : 1;
        return;
    }
    throw std::invalid_argument("wall name '" + name + "' is invalid: must be one of x-, x+, y-, y+, z-, z+");
}

}  // namespace healdem

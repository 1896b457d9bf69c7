#include "Wall.hpp"

#include <stdexcept>

#include "Validate.hpp"

namespace healdem {

void Wall::validate() const {
    if (axis < 0 || axis > 2 || (side != -1 && side != 1)) checkFields(*this, "Wall.");  // throws; name() needs both
    const std::string n = "Wall " + name();
    checkFields(*this, n + " ");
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

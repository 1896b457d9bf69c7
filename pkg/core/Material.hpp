// Material: what the scene itself needs of a particle material (a sphere's mass and starting kc,
// validation, saving). The contact model's material (pkg/dem/HealMat.hpp) derives from it and
// adds the constants its law reads; the scene keeps each material as an immutable copy.
#pragma once
#include <memory>
#include <string>

#include "Math.hpp"

namespace healdem {

class StateWriter;
class StateReader;

class Material {
public:
    virtual ~Material() = default;
    virtual std::string kind() const = 0;  // the type name, as in state files ("HealMat")
    virtual std::shared_ptr<Material> copy() const = 0;
    // Throws std::invalid_argument naming the first invalid parameter and its valid range.
    virtual void validate() const = 0;
    virtual Real sphereMass(Real radius) const = 0;  // of a sphere of it [mg]
    virtual Real startKc() const = 0;                // the kc a new particle of it starts with [mg/µs²]
    virtual void save(StateWriter& w) const = 0;
    virtual void load(StateReader& r) = 0;
};

// A default material of the named kind (for state files), or nullptr if unknown. Defined next
// to the list of every kind, pkg/dem/Factory.cpp.
std::shared_ptr<Material> makeMaterial(const std::string& kind);

}  // namespace healdem

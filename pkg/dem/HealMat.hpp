// HealMat: the material (MercuryDPM would say "species") of Luding's elasto-plastic, adhesive,
// viscous, frictional contact law, with the defaults of Herbst & Luding 2008, Table 1.
// Units: mm, mg, µs (force 1e3 N, stiffness 1e6 N/m, stress 1e9 Pa).
#pragma once
#include <memory>

#include "../core/Fields.hpp"
#include "../core/Material.hpp"

namespace healdem {

class Scene;

// Valid ranges: MODEL.md "Valid ranges"; k1 < k2 is checked by validate().
#define HEALMAT_FIELDS(F)                                                                                      \
    F(Real, density, 2, "mg/mm³", valid::above(0), Param, "particle density ρ")                                \
    F(Real, k1, 2.5, "mg/µs²", valid::above(0, " and < k2"), Param, "virgin loading stiffness k1")            \
    F(Real, k2, 5, "mg/µs²", valid::above(0), Param, "maximal un/re-loading stiffness k2")                     \
    F(Real, kc, 1, "mg/µs²", valid::atLeast(0), Param, "adhesion stiffness each particle starts with kc")     \
    F(Real, kt, 1, "mg/µs²", valid::atLeast(0), Param, "tangential spring stiffness kt")                      \
    F(Real, mu, 1, "", valid::atLeast(0), Param, "Coulomb friction coefficient μ")                            \
    F(Real, gamma_n, 5e-5, "mg/µs", valid::atLeast(0), Param, "normal viscosity γn")                          \
    F(Real, gamma_t, 1e-5, "mg/µs", valid::atLeast(0), Param, "tangential viscosity γt")                      \
    F(Real, phi_f, 0.05, "", valid::between(0, 1), Param, "dimensionless plastic (\"fluid\") overlap φf")

struct HealMat final : Material {
    HEALDEM_FIELDS(HealMat, HEALMAT_FIELDS)

    std::string kind() const override { return "HealMat"; }
    std::shared_ptr<Material> copy() const override { return std::make_shared<HealMat>(*this); }
    void validate() const override;
    Real sphereMass(Real radius) const override { return density * sphereVolume(radius); }
    Real startKc() const override { return kc; }
    void save(StateWriter& w) const override;
    void load(StateReader& r) override;
};

// Material m of the scene as the contact law's; std::invalid_argument if it is of another kind.
const HealMat& healMat(const Scene& scene, std::size_t m);

}  // namespace healdem

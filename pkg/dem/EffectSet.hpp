// Compile-time effect set of a specialised contact kernel (the run-time set: core/Effects.hpp).
#pragma once

namespace healdem {

template <bool A, bool F, bool VN, bool VT>
struct EffectSet {
    static constexpr bool adhesion = A;
    static constexpr bool friction = F;
    static constexpr bool normalViscosity = VN;
    static constexpr bool tangentialViscosity = F && VT;
};

}  // namespace healdem

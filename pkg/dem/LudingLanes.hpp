// The sphere-sphere geometry (Ig2_Sphere_Sphere_ScGeom) and the contact law
// (Law2_ScGeom_HealPhys_Luding) written once for a lane type T: Real (one pair) or an xsimd batch
// of Reals (as many pairs as the machine's vector register holds), for the vectorised pair kernel
// (issue: a batch of pairs at once). Every branch is computed and the lane's own is selected, with
// the scalar functions' operations in their order, so that every lane's numbers equal theirs bit
// for bit (tests/cpp/test_lanes.cpp; the build turns contraction off, -ffp-contract=off). The
// scalar functions stay the reference and the LawTester's; this is their transcription.
#pragma once
#include <xsimd/xsimd.hpp>

#include "../core/Math.hpp"

namespace healdem::lanes {

using Batch = xsimd::batch<Real>;  // the widest vector this build's target has
constexpr std::size_t kWidth = Batch::size;

template <class T>
struct Mask {
    using type = bool;
};
template <>
struct Mask<Batch> {
    using type = xsimd::batch_bool<Real>;
};
template <class T>
using MaskOf = typename Mask<T>::type;

// m ? a : b, lane by lane.
HEALDEM_INLINE Real select(bool m, Real a, Real b) { return m ? a : b; }
HEALDEM_INLINE Batch select(const MaskOf<Batch>& m, const Batch& a, const Batch& b) { return xsimd::select(m, a, b); }
// Whether any lane's mask is set: a branch no lane needs is skipped (its divisions and square
// roots are most of the law's cost; a batch rarely holds a sliding or an adhesive contact).
HEALDEM_INLINE bool anyOf(bool m) { return m; }
HEALDEM_INLINE bool anyOf(const MaskOf<Batch>& m) { return xsimd::any(m); }
HEALDEM_INLINE Real sqrtOf(Real x) { return std::sqrt(x); }
HEALDEM_INLINE Batch sqrtOf(const Batch& x) { return xsimd::sqrt(x); }
// std::max and std::min exactly (which operand an equal pair returns included).
template <class T>
HEALDEM_INLINE T maxOf(const T& a, const T& b) { return select(a < b, b, a); }
template <class T>
HEALDEM_INLINE T minOf(const T& a, const T& b) { return select(b < a, b, a); }

// Ip2's harmonicMean (Ip2_HealMat_HealMat_HealPhys.hpp), lane by lane: a where a == b, else
// 2ab/(a+b) where both are positive, else 0; the division only where a lane needs it.
template <class T>
HEALDEM_INLINE T harmonicMeanOf(const T& a, const T& b) {
    const auto same = a == b;
    if (!anyOf(!same)) return a;
    return select(same, a, select((a > T(0)) & (b > T(0)), T(2) * a * b / (a + b), T(0)));
}

template <class T>
struct V3 {
    T x, y, z;
};
template <class T>
HEALDEM_INLINE V3<T> operator+(const V3<T>& a, const V3<T>& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
template <class T>
HEALDEM_INLINE V3<T> operator-(const V3<T>& a, const V3<T>& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
template <class T>
HEALDEM_INLINE V3<T> operator*(const T& s, const V3<T>& a) { return {s * a.x, s * a.y, s * a.z}; }
template <class T>
HEALDEM_INLINE V3<T> scaled(const V3<T>& a, const T& s) { return {a.x * s, a.y * s, a.z * s}; }  // Eigen's v * s
template <class T>
HEALDEM_INLINE V3<T> divided(const V3<T>& a, const T& s) { return {a.x / s, a.y / s, a.z / s}; }
template <class T>
HEALDEM_INLINE T dot(const V3<T>& a, const V3<T>& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
template <class T>
HEALDEM_INLINE V3<T> cross(const V3<T>& a, const V3<T>& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class T, class M>
HEALDEM_INLINE V3<T> select(const M& m, const V3<T>& a, const V3<T>& b) {
    return {select(m, a.x, b.x), select(m, a.y, b.y), select(m, a.z, b.z)};
}

// One pair's (or one batch's) inputs and results; the constants are the pair's HealPhys.
template <class T>
struct Contact {
    // geometry inputs: r_ij (periodic shift applied), radii, v_i - v_j, spins
    V3<T> rij, vij, wi, wj;
    T ai, aj;
    // constants and history
    T k1, kt, gammaN, gammaT, mu, deltaStar, slope, kc, deltaMax;
    V3<T> xi;
    // results
    T delta, deltaDot, armI, armJ, fn, branch;  // branch: the Branch enum's value
    V3<T> normal, vt, ft;
};

// Ig2_Sphere_Sphere_ScGeom::go<velocity, spin> for touching pairs (|r_ij| > 0).
template <bool velocity, bool spin, class T>
HEALDEM_INLINE void geometry(Contact<T>& c) {
    const T dist = sqrtOf(dot(c.rij, c.rij));
    c.delta = c.ai + c.aj - dist;
    c.normal = scaled(c.rij, T(1) / dist);
    c.armI = c.ai - c.delta / T(2);
    c.armJ = c.aj - c.delta / T(2);
    if (velocity) {
        V3<T> vij = c.vij;  // v_i - v_j, taken by the caller
        if (spin) vij = vij + cross(c.normal, c.armI * c.wi + c.armJ * c.wj);
        const T vn = dot(c.normal, vij);
        c.deltaDot = -vn;
        c.vt = vij - vn * c.normal;
    }
}

// Law2_ScGeom_HealPhys_Luding::normal<Fx>.
template <class Fx, class T>
HEALDEM_INLINE void normal(Contact<T>& c) {
    const T d = c.delta;
    const auto virgin = d >= c.deltaMax;
    const T dm = minOf(maxOf(c.deltaMax, d), c.deltaStar);
    T f = c.k1 * d + c.slope * dm * (d - dm);
    const T kcEff = Fx::adhesion ? c.kc : T(0);
    const auto adhesive = f < -kcEff * d;
    c.deltaMax = dm;
    if (anyOf(adhesive)) {
        const T lowered = T(0.5) * (d + sqrtOf(d * d + T(4) * (c.k1 + kcEff) * d / c.slope));
        f = select(adhesive, -kcEff * d, f);
        c.deltaMax = select(adhesive, lowered, dm);
    }
    c.branch = select(adhesive, T(4), select(dm >= c.deltaStar, T(3), select(virgin, T(1), T(2))));
    c.fn = Fx::normalViscosity ? f + c.gammaN * c.deltaDot : f;
}

// Law2_ScGeom_HealPhys_Luding::tangential<Fx>; needs c.fn of this step.
template <class Fx, class T>
HEALDEM_INLINE void tangential(Contact<T>& c, const T& dt) {
    V3<T> xi = c.xi;
    const T len2 = dot(xi, xi);
    const T cn = dot(c.normal, xi);
    xi = xi - cn * c.normal;
    const auto turn = (cn * cn >= T(1e-16) * len2) & (len2 > T(0));
    const T eps = cn * cn / len2;
    const auto small = eps < T(1e-6);
    T factor = T(1) + eps * (T(0.5) + T(0.375) * eps);
    if (anyOf(turn & !small)) factor = select(small, factor, select(eps < T(1), T(1) / sqrtOf(T(1) - eps), T(0)));
    xi = select(turn, scaled(xi, factor), xi);
    xi = xi + scaled(c.vt, dt);
    V3<T> ft = (-c.kt) * xi;
    if (Fx::tangentialViscosity) ft = ft - c.gammaT * c.vt;
    const T kcEff = Fx::adhesion ? c.kc : T(0);
    const T ftMax = c.mu * maxOf(T(0), c.fn + kcEff * c.delta);
    const T ft2 = dot(ft, ft);
    const auto slip = ft2 > ftMax * ftMax;
    c.ft = ft;
    c.xi = xi;
    if (!anyOf(slip)) return;
    const V3<T> sliding = scaled(ft, ftMax / sqrtOf(ft2));
    V3<T> spring = sliding;
    if (Fx::tangentialViscosity) spring = spring + c.gammaT * c.vt;
    spring = select(c.kt > T(0), divided(spring, -c.kt), V3<T>{T(0), T(0), T(0)});
    c.ft = select(slip, sliding, ft);
    c.xi = select(slip, spring, xi);
}

}  // namespace healdem::lanes

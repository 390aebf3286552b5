#pragma once
// Lane-generic arithmetic for the force laws. A law written for a real type R runs either on
// double (one interaction) or on a pack (2 or 4 interactions side by side in one SIMD register, a
// GCC vector extension). Each lane performs exactly the IEEE operations of the scalar code, in the
// same order (and -ffp-contract=off forbids FMA contraction), so a pack gives bit-identical
// results to the scalar code lane by lane. Branches become masks: both sides are computed and one
// is kept per lane (sel); work that is rarely needed is skipped when no lane needs it (any).
//
// Packs are as wide as the registers the code is compiled for: Pack2 (SSE2, every x86-64) and Pack4
// (AVX; only inside functions compiled for it, gnu::target, chosen at run time). A pack wider than
// the target's registers compiles, but GCC then splits comparisons and selects into scalar code.
#include <dem/vec3.hpp>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>
#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace dem::lanes {

template <int W>
struct PackTypes {
  typedef double real __attribute__((vector_size(8 * W)));
  typedef std::int64_t mask __attribute__((vector_size(8 * W)));  // true lane: all bits set
};
using Pack2 = PackTypes<2>::real;
using Pack4 = PackTypes<4>::real;

// number of lanes of a real type
template <class R> inline constexpr int width = 1;
template <> inline constexpr int width<Pack2> = 2;
template <> inline constexpr int width<Pack4> = 4;
template <class R> concept Pack = width<R> > 1;

// the mask of a comparison: bool for double, an integer pack for a pack
template <class R> using Mask = decltype(R{} < R{});
template <class M> concept MaskPack = std::is_same_v<M, PackTypes<2>::mask> || std::is_same_v<M, PackTypes<4>::mask>;

// 3-vector of packs: component x of lane k is x[k]. The operators are those of Vec3, operand for
// operand, so that each lane computes what Vec3 computes.
template <class P>
struct PackVec3 {
  P x{}, y{}, z{};
  PackVec3& operator+=(const PackVec3& o) { x += o.x; y += o.y; z += o.z; return *this; }
  PackVec3& operator-=(const PackVec3& o) { x -= o.x; y -= o.y; z -= o.z; return *this; }
  PackVec3& operator*=(P s) { x *= s; y *= s; z *= s; return *this; }
};
template <class P> PackVec3<P> operator+(PackVec3<P> a, const PackVec3<P>& b) { return a += b; }
template <class P> PackVec3<P> operator-(PackVec3<P> a, const PackVec3<P>& b) { return a -= b; }
template <class P> PackVec3<P> operator-(const PackVec3<P>& a) { return {-a.x, -a.y, -a.z}; }
template <class P> PackVec3<P> operator*(PackVec3<P> a, P s) { return a *= s; }
template <class P> PackVec3<P> operator*(P s, PackVec3<P> a) { return a *= s; }
template <class P> PackVec3<P> operator*(PackVec3<P> a, double s) {
  P v;
  for (int k = 0; k < static_cast<int>(sizeof(P) / 8); ++k) v[k] = s;
  return a *= v;
}
template <class P> PackVec3<P> operator*(double s, const PackVec3<P>& a) { return a * s; }
template <class P> P dot(const PackVec3<P>& a, const PackVec3<P>& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
template <class P> PackVec3<P> cross(const PackVec3<P>& a, const PackVec3<P>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

// the 3-vector of a real type: Vec3 itself for double
template <class R> struct Vec3Of { using type = PackVec3<R>; };
template <> struct Vec3Of<double> { using type = Vec3; };
template <class R> using Vec = typename Vec3Of<R>::type;

// --- masks ---------------------------------------------------------------------------------------
inline bool any(bool m) { return m; }
inline bool all(bool m) { return m; }
inline bool lor(bool a, bool b) { return a || b; }
inline bool land(bool a, bool b) { return a && b; }
inline bool lnot(bool a) { return !a; }
// bit k: lane k of a pack mask (one instruction; GCC does not find it for a loop over the lanes).
// The AVX form is expanded only inside the functions compiled for AVX (always inlined there; GCC
// checks the instruction set where a builtin is expanded).
#if defined(__x86_64__)
[[gnu::always_inline]] inline int bits(PackTypes<2>::mask m) { return __builtin_ia32_movmskpd((__v2df)m); }
[[gnu::always_inline]] inline int bits(PackTypes<4>::mask m) { return __builtin_ia32_movmskpd256((__v4df)m); }
#else
template <class M> int bits(M m) {
  int r = 0;
  for (int k = 0; k < static_cast<int>(sizeof(M) / 8); ++k) r |= (m[k] != 0) << k;
  return r;
}
#endif
template <MaskPack M> [[gnu::always_inline]] inline bool any(M m) {
  return bits(m) != 0;
}
template <MaskPack M> [[gnu::always_inline]] inline bool all(M m) {
  return bits(m) == (1 << (sizeof(M) / 8)) - 1;
}
// the number of true lanes
inline int count(bool m) { return m; }
template <MaskPack M> [[gnu::always_inline]] inline int count(M m) {
  const unsigned b = bits(m);
  if constexpr (sizeof(M) == 16) return (b & 1) + (b >> 1);  // SSE2 has no popcnt instruction
  else return std::popcount(b);  // the AVX2 target adds popcnt
}
template <MaskPack M> M lor(M a, M b) { return a | b; }
template <MaskPack M> M land(M a, M b) { return a & b; }
template <MaskPack M> M lnot(M a) { return ~a; }
// lane k of a mask or a real, and setting it
inline bool lane(bool m, int) { return m; }
template <MaskPack M> bool lane(M m, int k) { return m[k] != 0; }
inline double lane(double v, int) { return v; }
template <Pack P> double lane(P v, int k) { return v[k]; }
inline void set_lane(bool& m, int, bool on) { m = on; }
template <MaskPack M> void set_lane(M& m, int k, bool on) { m[k] = on ? -1 : 0; }
inline void set_lane(double& v, int, double a) { v = a; }
template <Pack P> void set_lane(P& v, int k, double a) { v[k] = a; }

// --- per-lane functions, each the same IEEE operation as its scalar counterpart --------------------
inline double sel(bool m, double a, double b) { return m ? a : b; }
template <Pack P> P sel(Mask<P> m, P a, P b) { return m ? a : b; }
inline Vec3 sel(bool m, const Vec3& a, const Vec3& b) { return m ? a : b; }
template <Pack P> PackVec3<P> sel(Mask<P> m, const PackVec3<P>& a, const PackVec3<P>& b) {
  return {sel(m, a.x, b.x), sel(m, a.y, b.y), sel(m, a.z, b.z)};
}
inline double vsqrt(double a) { return std::sqrt(a); }
template <Pack P> P vsqrt(P a) {  // vectorised to sqrtpd (-fno-math-errno)
  P r;
  for (int k = 0; k < width<P>; ++k) r[k] = std::sqrt(a[k]);
  return r;
}
inline double vabs(double a) { return std::abs(a); }
template <Pack P> P vabs(P a) {  // clears the sign bit, as std::abs
  using M = Mask<P>;
  return (P)((M)a & (M{} + INT64_MAX));
}
template <class R> R vmax(R a, R b) { return sel(a < b, b, a); }  // std::max(a, b)
template <class R> R vmin(R a, R b) { return sel(b < a, b, a); }  // std::min(a, b)
template <class R> R splat(double a) {
  if constexpr (Pack<R>) {
    R r;
    for (int k = 0; k < width<R>; ++k) r[k] = a;
    return r;
  } else {
    return a;
  }
}

// --- loads and stores: lanes are consecutive entries of an array, or gathered by index -------------
template <class R> R load(const double* p) {
  if constexpr (Pack<R>) {
    R r;
    std::memcpy(&r, p, sizeof r);
    return r;
  } else {
    return *p;
  }
}
template <class R> void store(double* p, R v) {
  if constexpr (Pack<R>) std::memcpy(p, &v, sizeof v);
  else *p = v;
}
// lane k of a 3-vector
template <class R> Vec3 lane(const Vec<R>& v, int k) {
  if constexpr (Pack<R>) return {v.x[k], v.y[k], v.z[k]};
  else return v;
}
// a[idx[k]] in lane k. In packs of 4 each Vec3 is loaded whole (a masked load: the fourth double,
// past the Vec3, is not read) and the 4 x 3 block is transposed in registers: 11 instructions
// instead of 24 element loads and inserts.
template <class R> [[gnu::always_inline]] inline Vec<R> gather(const Vec3* a, const int* idx) {
#if defined(__x86_64__)
  if constexpr (width<R> == 4) {  // (x, y, z, -) of each lane, transposed
    using M = PackTypes<4>::mask;
    const M xyz = {-1, -1, -1, 0};
    auto row = [&](int k) {
      return __builtin_ia32_maskloadpd256(reinterpret_cast<const R*>(&a[idx[k]]), (__v4di)xyz);
    };
    const R q0 = row(0), q1 = row(1), q2 = row(2), q3 = row(3);
    const R t0 = __builtin_shufflevector(q0, q1, 0, 4, 2, 6);  // x0 x1 z0 z1
    const R t1 = __builtin_shufflevector(q0, q1, 1, 5, 3, 7);  // y0 y1 .  .
    const R t2 = __builtin_shufflevector(q2, q3, 0, 4, 2, 6);  // x2 x3 z2 z3
    const R t3 = __builtin_shufflevector(q2, q3, 1, 5, 3, 7);  // y2 y3 .  .
    return {__builtin_shufflevector(t0, t2, 0, 1, 4, 5), __builtin_shufflevector(t1, t3, 0, 1, 4, 5),
            __builtin_shufflevector(t0, t2, 2, 3, 6, 7)};
  }
#endif
  if constexpr (Pack<R>) {
    Vec<R> r;
    for (int k = 0; k < width<R>; ++k) {
      const Vec3& q = a[idx[k]];
      r.x[k] = q.x;
      r.y[k] = q.y;
      r.z[k] = q.z;
    }
    return r;
  } else {
    return a[idx[0]];
  }
}
// The six doubles (a, b) of lane k to base + 6 slot[k] (a force and a torque into a row slot). In
// packs of 4 by a 4 x 4 transpose in registers (a.x a.y a.z b.x: one 32-byte store per lane) and
// pairs (b.y b.z: one 16-byte store per lane), instead of 24 element extracts and stores.
template <class R>
[[gnu::always_inline]] inline void scatter(double* base, const int* slot, const Vec<R>& a, const Vec<R>& b) {
  if constexpr (width<R> == 4) {
    const R t0 = __builtin_shufflevector(a.x, a.y, 0, 4, 2, 6);  // ax0 ay0 ax2 ay2
    const R t1 = __builtin_shufflevector(a.x, a.y, 1, 5, 3, 7);  // ax1 ay1 ax3 ay3
    const R t2 = __builtin_shufflevector(a.z, b.x, 0, 4, 2, 6);  // az0 bx0 az2 bx2
    const R t3 = __builtin_shufflevector(a.z, b.x, 1, 5, 3, 7);  // az1 bx1 az3 bx3
    const R u0 = __builtin_shufflevector(b.y, b.z, 0, 4, 2, 6);  // by0 bz0 by2 bz2
    const R u1 = __builtin_shufflevector(b.y, b.z, 1, 5, 3, 7);  // by1 bz1 by3 bz3
    using H = PackTypes<2>::real;
    auto put = [&](int k, R r, H h) {
      std::memcpy(base + 6 * slot[k], &r, sizeof r);
      std::memcpy(base + 6 * slot[k] + 4, &h, sizeof h);
    };
    put(0, __builtin_shufflevector(t0, t2, 0, 1, 4, 5), __builtin_shufflevector(u0, u0, 0, 1));
    put(1, __builtin_shufflevector(t1, t3, 0, 1, 4, 5), __builtin_shufflevector(u1, u1, 0, 1));
    put(2, __builtin_shufflevector(t0, t2, 2, 3, 6, 7), __builtin_shufflevector(u0, u0, 2, 3));
    put(3, __builtin_shufflevector(t1, t3, 2, 3, 6, 7), __builtin_shufflevector(u1, u1, 2, 3));
  } else {
    for (int k = 0; k < width<R>; ++k) {
      const Vec3 p = lane<R>(a, k), q = lane<R>(b, k);
      const double v[6] = {p.x, p.y, p.z, q.x, q.y, q.z};
      std::memcpy(base + 6 * slot[k], v, sizeof v);
    }
  }
}

}  // namespace dem::lanes

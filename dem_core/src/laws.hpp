#pragma once
// Force laws of dem_core, all in one place, as small pure functions. The model table at the bottom
// (model_table()) declares each model's parameters with units and defaults; simulation.cpp calls
// these functions from its kernels.
//
// Conventions: n is the unit normal from particle i to particle j (or from the wall to the
// particle); "force" is the force on j (on the particle for walls); the normal scalar is positive
// when repulsive (compression).
#include <dem/simulation.hpp>
#include <dem/vec3.hpp>

#include "lanes.hpp"

#include <algorithm>
#include <limits>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

namespace dem::laws {

// ---------------------------------------------------------------------------------------------
// Hertz-Mindlin (no-slip), EDEM form.
//   1/E* = (1-v1^2)/E1 + (1-v2^2)/E2,  E = 2G(1+v);  1/G* = (2-v1)/G1 + (2-v2)/G2
//   F_n = 4/3 E* sqrt(R*) d^1.5,  S_n = 2 E* sqrt(R* d),  F_n^d = -2 sqrt(5/6) beta sqrt(S_n m*) v_n
//   S_t = 8 G* sqrt(R* d),  F_t = -S_t xi,  F_t^d = -2 sqrt(5/6) beta sqrt(S_t m*) v_t,  |F_t| <= mu_s F_n
//   beta = ln e / sqrt(ln^2 e + pi^2)
//
// The contact laws are templates on the real type R (lanes.hpp): double for one contact, a pack
// for several contacts in SIMD lanes (the bond kernel), with the same operations in each lane.
template <class R>
struct HertzCoeffsT {
  R e_star{}, g_star{};
  R damp{};  // 2 sqrt(5/6) |beta|
  R mu_s{}, mu_r{};
  R st_over_sn_sqrt{};  // sqrt(S_t / S_n) = sqrt(4 G* / E*)
};
using HertzCoeffs = HertzCoeffsT<double>;

inline double damping_beta(double restitution) {
  const double l = std::log(restitution);
  return std::abs(l) / std::sqrt(l * l + std::numbers::pi * std::numbers::pi);
}

inline HertzCoeffs hertz_coeffs(const Material& a, const Material& b, const PairProperties& p) {
  const double ea = 2 * a.shear_modulus * (1 + a.poisson_ratio);
  const double eb = 2 * b.shear_modulus * (1 + b.poisson_ratio);
  HertzCoeffs c;
  c.e_star = 1.0 / ((1 - a.poisson_ratio * a.poisson_ratio) / ea + (1 - b.poisson_ratio * b.poisson_ratio) / eb);
  c.g_star = 1.0 / ((2 - a.poisson_ratio) / a.shear_modulus + (2 - b.poisson_ratio) / b.shear_modulus);
  c.damp = 2 * std::sqrt(5.0 / 6.0) * damping_beta(p.restitution);
  c.mu_s = p.static_friction;
  c.mu_r = p.rolling_friction;
  c.st_over_sn_sqrt = std::sqrt(4 * c.g_star / c.e_star);
  return c;
}

template <class R>
struct HertzResultT {
  R fn_elastic{};    // N, elastic normal force (>= 0)
  R fn{};            // N, with damping
  lanes::Vec<R> ft;  // N, tangential force on j
  R energy{};        // J, stored elastic energy (normal + tangential spring)
};
using HertzResult = HertzResultT<double>;

// overlap > 0; vrel = velocity of j's contact point relative to i's; rate_scale divides the rates
// seen by the viscous terms (quasi-static speed scaling); xi is the tangential spring history.
// The Coulomb branch (sliding or sticking) is selected per lane.
template <class R>
inline HertzResultT<R> hertz_mindlin(const HertzCoeffsT<R>& c, const lanes::Vec<R>& n, R overlap, R r_star,
                                     R m_star_physical, const lanes::Vec<R>& vrel, double dt, double rate_scale,
                                     lanes::Vec<R>& xi) {
  using lanes::sel, lanes::vsqrt;
  using V = lanes::Vec<R>;
  HertzResultT<R> out;
  const R a = vsqrt(r_star * overlap);
  const R sn = 2.0 * c.e_star * a;
  const R st = 8.0 * c.g_star * a;
  const R vn = dot(vrel, n);
  // sqrt(S_n m*) once; sqrt(S_t m*) = sqrt(S_n m*) sqrt(4 G*/E*)
  const R cn = c.damp * vsqrt(sn * m_star_physical) * rate_scale;
  const R ct = cn * c.st_over_sn_sqrt;
  out.fn_elastic = (2.0 / 3.0) * sn * overlap;
  out.fn = out.fn_elastic - cn * vn;
  // keep the history in the current tangent plane (the contact rotates by a small angle per step;
  // the projection changes the magnitude only at second order in that angle)
  xi -= dot(xi, n) * n;
  const V vt = vrel - vn * n;
  xi += vt * dt;
  const V fs = -st * xi;
  const R limit = c.mu_s * lanes::vmax(out.fn, R{});
  const R fs2 = dot(fs, fs);
  // gross sliding: the spring sits at the Coulomb limit; otherwise spring plus dashpot, the sum
  // capped at the limit. Each lane needs at most one of the two scalings limit / |f|, so one
  // square root and one division serve both.
  const auto slide = fs2 > limit * limit;
  out.ft = fs - ct * vt;
  const R f2 = dot(out.ft, out.ft);
  const auto cap = lanes::land(lanes::lnot(slide), f2 > limit * limit);
  if (lanes::any(lanes::lor(slide, cap))) {
    const R q = limit / vsqrt(sel(slide, fs2, f2));
    const R s = sel(fs2 > 0, q, R{});  // sliding
    xi = sel(slide, xi * s, xi);
    out.ft = sel(slide, fs * s, sel(cap, out.ft * q, out.ft));
  }
  out.energy = 0.4 * out.fn_elastic * overlap + 0.5 * st * dot(xi, xi);
  return out;
}

// Rolling friction, EDEM type A (constant directional torque): tau_i = -mu_r F_n R_i w_hat, with
// w_hat the unit relative angular velocity (w_i - w_j). Returns the torque on i per unit lever arm
// (between two spheres the caller uses the mean of their lever arms on both, so that the torques are
// equal and opposite; on a wall, the sphere's own).
template <class R>
inline lanes::Vec<R> rolling_torque_unit(R mu_r, R fn_elastic, const lanes::Vec<R>& w_rel) {
  const R w2 = dot(w_rel, w_rel);
  const auto off = lanes::lor(mu_r <= 0, w2 <= 1e-30);
  if (lanes::all(off)) return {};
  return lanes::sel(off, lanes::Vec<R>{}, (-mu_r * fn_elastic / lanes::vsqrt(w2)) * w_rel);
}

// ---------------------------------------------------------------------------------------------
// Parallel bond (Potyondy & Cundall 2004, as in EDEM): incremental forces and moments
//   dF_n = -v_n S_n A dt,  dF_t = -v_t S_t A dt,  dM_n = -w_n S_t J dt,  dM_t = -w_t S_n (J/2) dt
//   A = pi R_B^2, J = pi R_B^4 / 2
// Breaks when  sigma = -F_n/A + 2|M_t| R_B/J > sigma_c  or  tau = |F_t|/A + |M_n| R_B/J > tau_c.
struct BondCoeffs {
  double area = 0, polar = 0, radius = 0;
  double kn = 0, kt = 0;    // N/m:   S_n A, S_t A
  double ktw = 0, kb = 0;   // N m:   S_t J, S_n J/2
  double sigma_c = 0, tau_c = 0;
};
inline BondCoeffs bond_coeffs(const BondParameters& b) {
  BondCoeffs c;
  c.radius = b.radius;
  c.area = std::numbers::pi * b.radius * b.radius;
  c.polar = 0.5 * std::numbers::pi * b.radius * b.radius * b.radius * b.radius;
  c.kn = b.normal_stiffness * c.area;
  c.kt = b.tangential_stiffness * c.area;
  c.ktw = b.tangential_stiffness * c.polar;
  c.kb = b.normal_stiffness * 0.5 * c.polar;
  c.sigma_c = b.critical_normal_stress;
  c.tau_c = b.critical_tangential_stress;
  return c;
}

template <class R>
struct BondStateT {
  R fn{};            // N, along n, positive in compression
  lanes::Vec<R> ft;  // N, tangential force on j
  R mn{};            // N m, twisting moment on j about n
  lanes::Vec<R> mt;  // N m, bending moment on j
};
using BondState = BondStateT<double>;

// Keep a shear vector in the plane normal to the bond as the bond turns (projection; the bond
// turns by a small angle per step, so the magnitude changes only at second order).
template <class V>
inline void rotate_into_plane(V& v, const V& n) { v -= dot(v, n) * n; }

// The stiffnesses times the time step, for parallel_bond_update.
struct BondIncrementCoeffs {
  double kn_dt = 0, kt_dt = 0, ktw_dt = 0, kb_dt = 0;
};
inline BondIncrementCoeffs bond_increment_coeffs(const BondCoeffs& c, double dt) {
  return {c.kn * dt, c.kt * dt, c.ktw * dt, c.kb * dt};
}

// vrel: velocity of j's contact point relative to i's; wrel = w_j - w_i.
template <class R>
inline void parallel_bond_update(const BondIncrementCoeffs& k, const lanes::Vec<R>& n, const lanes::Vec<R>& vrel,
                                 const lanes::Vec<R>& wrel, BondStateT<R>& s) {
  rotate_into_plane(s.ft, n);
  rotate_into_plane(s.mt, n);
  const R vn = dot(vrel, n);
  const R wn = dot(wrel, n);
  s.fn -= k.kn_dt * vn;
  s.ft -= k.kt_dt * (vrel - vn * n);
  s.mn -= k.ktw_dt * wn;
  s.mt -= k.kb_dt * (wrel - wn * n);
}

// The breakage test without square roots: sigma > sigma_c or tau > tau_c.
inline bool bond_exceeds_normal(const BondCoeffs& c, const BondState& s) {
  const double rhs = c.sigma_c + s.fn / c.area;  // 2|M_t|R/J > sigma_c + F_n/A
  if (rhs < 0) return true;
  const double k = 2 * c.radius / c.polar;
  return k * k * dot(s.mt, s.mt) > rhs * rhs;
}
inline bool bond_exceeds_shear(const BondCoeffs& c, const BondState& s) {
  const double rhs = c.tau_c - std::abs(s.mn) * c.radius / c.polar;  // |F_t|/A > tau_c - |M_n|R/J
  if (rhs < 0) return true;
  return dot(s.ft, s.ft) > rhs * rhs * c.area * c.area;
}
inline double bond_normal_stress(const BondCoeffs& c, const BondState& s) {
  return -s.fn / c.area + 2 * norm(s.mt) * c.radius / c.polar;
}
inline double bond_shear_stress(const BondCoeffs& c, const BondState& s) {
  return norm(s.ft) / c.area + std::abs(s.mn) * c.radius / c.polar;
}
inline double bond_energy(const BondCoeffs& c, const BondState& s) {
  double e = 0;
  if (c.kn > 0) e += 0.5 * s.fn * s.fn / c.kn;
  if (c.kt > 0) e += 0.5 * dot(s.ft, s.ft) / c.kt;
  if (c.ktw > 0) e += 0.5 * s.mn * s.mn / c.ktw;
  if (c.kb > 0) e += 0.5 * dot(s.mt, s.mt) / c.kb;
  return e;
}

// ---------------------------------------------------------------------------------------------
// Bond extensions (all off by default; the brittle bond above is the m = 0, w = 0, beta = 0 case).
//
// Strength heterogeneity: w_b = (-ln(1 - u))^(1/m) / Gamma(1 + 1/m), u uniform in (0, 1) -- the
// inverse CDF of a Weibull distribution of modulus m and unit scale, divided by its mean so that
// E[w_b] = 1 (the mean strength stays sigma_c, tau_c; only the scatter is added). Its coefficient
// of variation is sqrt(Gamma(1 + 2/m) / Gamma(1 + 1/m)^2 - 1).
inline double weibull_unit_mean(double u, double m) {
  return std::pow(-std::log1p(-u), 1.0 / m) / std::tgamma(1.0 + 1.0 / m);
}
inline double weibull_cv(double m) {
  const double g1 = std::tgamma(1.0 + 1.0 / m);
  return std::sqrt(std::tgamma(1.0 + 2.0 / m) / (g1 * g1) - 1.0);
}
// u in (0, 1) from 64 random bits: the top 53 bits, centred in their interval (never 0 or 1), so
// the draw is the same with any standard library (std::uniform_real_distribution is not).
inline double unit_open(std::uint64_t bits) { return (static_cast<double>(bits >> 11) + 0.5) * 0x1.0p-53; }

// The elastic stress ratio of a bond, r = max(sigma / sigma_c, tau / tau_c), with the breakage
// rule's stresses (sigma tension-positive: compression alone never reaches r > 1) and that bond's
// current critical stresses; `tensile` says which of the two governs.
struct StressRatio {
  double r = 0;
  bool tensile = true;
};
inline StressRatio bond_stress_ratio(const BondCoeffs& c, const BondState& s, double sigma_c, double tau_c) {
  const double rn = bond_normal_stress(c, s) / sigma_c, rt = bond_shear_stress(c, s) / tau_c;
  return rn >= rt ? StressRatio{rn, true} : StressRatio{rt, false};
}

// Softening (linear cohesive law, e.g. Hillerborg et al. 1976; bilinear bond softening in BPM):
// with r_max the history maximum of the elastic stress ratio and w the softening ratio, the bond
// transmits (1 - D) times its elastic forces and moments,
//   1 - D = 1                             for r_max <= 1,
//   1 - D = (1 - (r_max - 1) / w) / r_max  for 1 < r_max < 1 + w,
// so the transmitted stress (1 - D) r sigma_c falls linearly from sigma_c (r = 1) to 0 (r = 1 + w)
// on loading, and unloads along the secant (D is irreversible). Fracture energy per unit bond
// area in pure tension: G = 1/2 sigma_c^2 / S_n (1 + w). The bond fails when r_max >= 1 + w
// (w = 0: when r_max > 1, the brittle rule).
inline bool softening_failed(double r_max, double w) { return r_max > 1 && r_max >= 1 + w; }
inline double softening_transmitted_fraction(double r_max, double w) {
  if (r_max <= 1) return 1;
  if (w <= 0 || r_max >= 1 + w) return 0;
  return (1 - (r_max - 1) / w) / r_max;
}

// Rate-dependent strength: the log-linear strength-rate relation (strength gain beta per decade of
// deformation rate above a reference rate), common for biological and polymeric materials:
//   gain = 1 + beta log10(max(rate, rate_ref) / rate_ref).
inline double rate_strength_gain(double rate, double rate_ref, double beta) {
  return rate > rate_ref ? 1 + beta * std::log10(rate / rate_ref) : 1.0;
}
// First-order low-pass filter of the rate (suppresses particle vibration): rate += a (raw - rate),
// a = min(dt / T, 1) (a = 1: no filtering).
inline double filter_rate(double rate, double raw, double a) { return rate + a * (raw - rate); }

// ---------------------------------------------------------------------------------------------
// Cundall non-viscous ("local") damping of one component (or of each lane; no branches, as the
// velocity's sign is unpredictable).
template <class R>
inline R local_damping(R f, R v, double alpha) {
  const R d = alpha * lanes::vabs(f);
  return lanes::sel(v > 0, f - d, lanes::sel(v < 0, f + d, f));
}

// ---------------------------------------------------------------------------------------------
// Rayleigh time step of a sphere: pi R sqrt(rho/G) / (0.1631 v + 0.8766)
inline double rayleigh_time_step(double radius, double density, double shear_modulus, double poisson) {
  return std::numbers::pi * radius * std::sqrt(density / shear_modulus) / (0.1631 * poisson + 0.8766);
}

// ---------------------------------------------------------------------------------------------
// Wall contact geometry: overlap and normal (from the wall towards the particle) of a sphere of
// radius r centred at q (in the wall frame) with a plane, an axis-aligned box or a triangle mesh
// (the closest triangle only).
struct WallHit {
  double overlap = -1;
  Vec3 n;
};

inline Vec3 closest_on_triangle(const Vec3& p, const Triangle& t) {  // Ericson, Real-Time Collision Detection 5.1.5
  const Vec3 ab = t.b - t.a, ac = t.c - t.a, ap = p - t.a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return t.a;
  const Vec3 bp = p - t.b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return t.b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return t.a + (d1 / (d1 - d3)) * ab;
  const Vec3 cp = p - t.c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return t.c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return t.a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return t.b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (t.c - t.b);
  const double denom = 1.0 / (va + vb + vc);
  return t.a + (vb * denom) * ab + (vc * denom) * ac;
}

// q: particle centre in the wall's reference frame (wall translation removed)
inline WallHit wall_hit(const WallSpec& w, const Vec3& q, double r) {
  WallHit h;
  switch (w.kind) {
    case WallKind::plane: {
      const double s = dot(q - w.point, w.normal);
      h.overlap = r - s;
      h.n = w.normal;
      break;
    }
    case WallKind::box: {
      const Vec3 d = q - w.center;
      const Vec3 c{std::clamp(d.x, -w.half_extents.x, w.half_extents.x), std::clamp(d.y, -w.half_extents.y, w.half_extents.y),
                   std::clamp(d.z, -w.half_extents.z, w.half_extents.z)};
      const Vec3 e = d - c;
      const double dist = norm(e);
      if (dist > 0) {
        h.overlap = r - dist;
        h.n = e * (1.0 / dist);
      } else {  // centre inside the box: push out through the nearest face
        double best = std::numeric_limits<double>::max();
        for (int k = 0; k < 3; ++k) {
          const double dk = d[k], hk = w.half_extents[k];
          const double depth = hk - std::abs(dk);
          if (depth < best) {
            best = depth;
            h.n = Vec3{k == 0 ? 1.0 : 0.0, k == 1 ? 1.0 : 0.0, k == 2 ? 1.0 : 0.0} * (dk >= 0 ? 1.0 : -1.0);
          }
        }
        h.overlap = r + best;
      }
      break;
    }
    case WallKind::mesh: {
      double best = std::numeric_limits<double>::max();
      for (const auto& t : w.triangles) {
        const Vec3 cp = closest_on_triangle(q, t);
        const Vec3 e = q - cp;
        const double d2 = dot(e, e);
        if (d2 < best) {
          best = d2;
          const double dist = std::sqrt(d2);
          if (dist > 0) {
            h.n = e * (1.0 / dist);
          } else {
            const Vec3 nn = cross(t.b - t.a, t.c - t.a);
            h.n = nn * (1.0 / norm(nn));
          }
          h.overlap = r - dist;
        }
      }
      break;
    }
  }
  return h;
}

}  // namespace dem::laws

// The engine: state in structure-of-arrays, bonds and contact pairs in their own arrays, force
// kernels that write into the bond / pair / wall-contact slot, then a per-particle gather in fixed
// order (no atomics; bit-identical for the same input whatever the thread count).
#include <dem/simulation.hpp>

#include "laws.hpp"

#include <fmt/format.h>
#include <omp.h>
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <cmath>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <random>
#include <set>
#include <string_view>
#include <thread>
#include <type_traits>
#include <tuple>

namespace dem {

namespace {
constexpr uint8_t kIntact = 0, kNewTensile = 1, kNewShear = 2, kBroken = 8;

// Force and torque on one particle from one interaction: each kernel writes its interaction's two
// slots, each particle then sums its row in fixed order.
struct Slot {
  Vec3 F, T;
};
// A force and a torque side by side, (F.x, F.y | F.z, T.x | T.y, T.z) in three SSE2 packs, for the
// per-particle gather: component by component the same additions (and damping) as two Vec3s, in
// half the instructions.
struct Wrench {
  lanes::Pack2 a, b, c;
  static_assert(sizeof(Slot) == 6 * sizeof(double));
  static Wrench of(const Slot& s) {  // its 48 bytes as three pairs
    Wrench r;
    const auto* bytes = reinterpret_cast<const unsigned char*>(&s);
    std::memcpy(&r.a, bytes, 16);
    std::memcpy(&r.b, bytes + 16, 16);
    std::memcpy(&r.c, bytes + 32, 16);
    return r;
  }
  static Wrench of(const Vec3& F, const Vec3& T) {
    using lanes::Pack2;
    return {Pack2{F.x, F.y}, Pack2{F.z, T.x}, Pack2{T.y, T.z}};
  }
  Wrench& operator+=(const Wrench& o) {
    a += o.a;
    b += o.b;
    c += o.c;
    return *this;
  }
  // Cundall local damping of each component against the velocity (v, w) in the same layout
  void damp(const Wrench& vw, double alpha) {
    a = laws::local_damping(a, vw.a, alpha);
    b = laws::local_damping(b, vw.b, alpha);
    c = laws::local_damping(c, vw.c, alpha);
  }
  Vec3 force() const { return {a[0], a[1], b[0]}; }
  Vec3 torque() const { return {b[1], c[0], c[1]}; }
};

// The components of an array of 3-vectors in three arrays: consecutive entries load as one pack.
struct Vec3Columns {
  std::vector<double> x, y, z;
  void resize(std::size_t n) { x.resize(n); y.resize(n); z.resize(n); }
  Vec3 operator[](std::size_t k) const { return {x[k], y[k], z[k]}; }
  void set(std::size_t k, const Vec3& v) { x[k] = v.x; y[k] = v.y; z[k] = v.z; }
  template <class R> lanes::Vec<R> load(std::size_t k) const {
    return {lanes::load<R>(&x[k]), lanes::load<R>(&y[k]), lanes::load<R>(&z[k])};
  }
  template <class R> void store(std::size_t k, const lanes::Vec<R>& v) {
    lanes::store<R>(&x[k], v.x); lanes::store<R>(&y[k], v.y); lanes::store<R>(&z[k], v.z);
  }
};

// Per-bond constants, set when the bonds are formed; one array per field, so that the bond kernel
// loads a field of consecutive bonds as one pack.
struct BondConstants {
  std::vector<int> i, j;             // ends
  std::vector<int> si, sj;           // their slots in brow
  std::vector<int> hci;              // Hertz coefficients of the material pair
  std::vector<double> fi;            // r_i / (r_i + r_j): the bond plane's position along i -> j
  std::vector<double> rsum;          // contact reach: Hertz-Mindlin contact when closer; r_i + r_j, or the
                                     // centre distance at formation where the spheres overlapped then,
                                     // which grows back to r_i + r_j as a broken pair's fragments part
  std::vector<double> radi, radj;    // r_i, r_j
  std::vector<double> rstar, mstar;  // contact R* and physical m*
  void resize(std::size_t n) {
    for (auto* a : {&i, &j, &si, &sj, &hci}) a->resize(n);
    for (auto* a : {&fi, &rsum, &radi, &radj, &rstar, &mstar}) a->resize(n);
  }
};
// The incremental state of the bonds (a laws::BondState per bond), one array per component.
struct BondStates {
  std::vector<double> fn, mn;
  Vec3Columns ft, mt;
  void resize(std::size_t n) { fn.resize(n); mn.resize(n); ft.resize(n); mt.resize(n); }
  laws::BondState operator[](std::size_t b) const { return {fn[b], ft[b], mn[b], mt[b]}; }
  template <class R> laws::BondStateT<R> load(std::size_t b) const {
    return {lanes::load<R>(&fn[b]), ft.load<R>(b), lanes::load<R>(&mn[b]), mt.load<R>(b)};
  }
  template <class R> void store(std::size_t b, const laws::BondStateT<R>& s) {
    lanes::store<R>(&fn[b], s.fn); ft.store<R>(b, s.ft); lanes::store<R>(&mn[b], s.mn); mt.store<R>(b, s.mt);
  }
};

// Hertz-Mindlin between spheres i and j, unit normal n (i -> j), overlap > 0: the force on j and
// the torques on i and j (with type A rolling friction); R: one contact or a pack of them
// (lanes.hpp). Always inlined: it is the inner part of the hot bond kernel, which has several
// instantiations, so GCC's heuristics would otherwise call it.
template <class R>
[[gnu::always_inline]] inline void sphere_contact(const laws::HertzCoeffsT<R>& c, const lanes::Vec<R>& n, R overlap,
                                                  R radi, R radj, R rstar, R mstar, const lanes::Vec<R>& vi,
                                                  const lanes::Vec<R>& wi, const lanes::Vec<R>& vj,
                                                  const lanes::Vec<R>& wj, double dt, double rs, lanes::Vec<R>& xi,
                                                  lanes::Vec<R>& F, lanes::Vec<R>& Ti, lanes::Vec<R>& Tj) {
  using V = lanes::Vec<R>;
  const R ri = radi - 0.5 * overlap, rj = radj - 0.5 * overlap;
  const V vrel = (vj + cross(wj, -rj * n)) - (vi + cross(wi, ri * n));
  const laws::HertzResultT<R> h = laws::hertz_mindlin(c, n, overlap, rstar, mstar, vrel, dt, rs, xi);
  const V nxf = cross(n, h.ft);
  Ti = -ri * nxf;
  Tj = -rj * nxf;
  // The rolling torque acts on both spheres with one lever arm, the mean of the two, so that it is
  // an internal couple: +T on i and -T on j conserve the angular momentum. Lever arms r_i on i and
  // r_j on j, as before 2026-12-24, left (r_i - r_j) * tu unbalanced wherever the radii differ.
  // Equal radii give exactly r_i (EDEM's type A magnitude, mu_r F_n R_i): rice and wheat unchanged.
  const V tu = (0.5 * (ri + rj)) * laws::rolling_torque_unit(c.mu_r, h.fn_elastic, wi - wj);
  Ti += tu;
  Tj -= tu;
  F = h.fn * n + h.ft;
}

// counts of the bond kernel
struct BondCounts {
  std::size_t newly = 0;     // bonds that broke this step
  std::size_t touching = 0;  // bonded pairs whose spheres touch
  BondCounts operator+(const BondCounts& o) const { return {newly + o.newly, touching + o.touching}; }
};

// One step of the bonded pairs: the parallel bond while intact, its breakage test, plus
// Hertz-Mindlin whenever the spheres touch. pair<R>(b) handles bond b (R = double) or the bonds
// b .. b + width<R> - 1 in the lanes of a pack: consecutive bonds, whose per-bond data lie next to
// each other (BondConstants, BondStates), and whose ends' positions and velocities are gathered.
// A pack computes every branch for all of its lanes and keeps per lane what the scalar code would
// have computed (the skipped sides are masked; they may hold NaN, never stored).
struct BondPass {
  // per bond
  const BondConstants* g = nullptr;
  BondStates* s = nullptr;
  Vec3Columns* hist = nullptr;  // Hertz-Mindlin tangential history (zero while apart)
  uint8_t* brk = nullptr;       // kIntact, kNew*, kBroken
  Slot* row = nullptr;          // the two row slots of each bond
  double* reach = nullptr;      // g->rsum, written for each pack with a broken lane (its reach grows, below)
  // per particle, per material pair
  const Vec3 *X = nullptr, *V = nullptr, *W = nullptr;
  const laws::HertzCoeffs* hc = nullptr;
  // constants
  laws::BondCoeffs c;
  laws::BondIncrementCoeffs inc;
  double inv_area = 0, area2 = 0, r_over_j = 0, kbend2 = 0;
  double dt = 0, rs = 0;
  // the bond extensions (the Extended instantiation only)
  bool weibull = false, soften = false, rated = false;
  double wsoft = 0, beta = 0, rate_ref = 0, inv_speed = 0, rate_a = 1;
  const double* wfac = nullptr;
  double* rmax = nullptr;
  double* rate = nullptr;

  // lanes whose bond is intact (almost always all of them: one test for the common case)
  template <class R> static lanes::Mask<R> intact(const uint8_t* p) {
    if constexpr (lanes::Pack<R>) {
      constexpr int L = lanes::width<R>;
      static_assert(kIntact == 0);
      const unsigned char none[L] = {};
      if (std::memcmp(p, none, L) == 0) return lanes::Mask<R>{} == lanes::Mask<R>{};  // all lanes true
      lanes::Mask<R> m{};
      for (int k = 0; k < L; ++k) lanes::set_lane(m, k, p[k] == kIntact);
      return m;
    } else {
      return *p == kIntact;
    }
  }
  // the Hertz coefficients of each lane's material pair (one lookup when the lanes share it)
  template <class R> laws::HertzCoeffsT<R> coeffs(const int* idx) const {
    if constexpr (lanes::Pack<R>) {
      constexpr int L = lanes::width<R>;
      if (std::equal(idx + 1, idx + L, idx)) {
        const laws::HertzCoeffs& h = hc[idx[0]];
        using lanes::splat;
        return {splat<R>(h.e_star), splat<R>(h.g_star), splat<R>(h.damp), splat<R>(h.mu_s), splat<R>(h.mu_r),
                splat<R>(h.st_over_sn_sqrt)};
      }
      laws::HertzCoeffsT<R> r;
      for (int k = 0; k < L; ++k) {
        const laws::HertzCoeffs& h = hc[idx[k]];
        r.e_star[k] = h.e_star;
        r.g_star[k] = h.g_star;
        r.damp[k] = h.damp;
        r.mu_s[k] = h.mu_s;
        r.mu_r[k] = h.mu_r;
        r.st_over_sn_sqrt[k] = h.st_over_sn_sqrt;
      }
      return r;
    } else {
      return hc[*idx];
    }
  }

  // The bond extensions' verdict on intact bond b after this step's increment (state s; vrel and
  // dist: the relative velocity of its contact points and its length): whether it fails, in which
  // mode, and the share (1 - D) of its elastic forces and moments that it transmits.
  struct ExtendedVerdict {
    bool fail = false, tensile = false;
    double keep = 1;
  };
  ExtendedVerdict extended_rule(long b, const laws::BondState& s, const Vec3& vrel, double dist) const {
    ExtendedVerdict r;
    // This bond's strength is its Weibull factor times the rate gain (the gain sees the physical
    // rate |v_rel| / L / speed_scale, filtered with the physical time constant).
    const double base = weibull ? wfac[b] : 1.0;
    if (rated) rate[b] = laws::filter_rate(rate[b], norm(vrel) / dist * inv_speed, rate_a);
    // The gain is >= 1, so a bond below `seen` x its static strength (seen: the largest stress
    // ratio it went through, 1 while elastic) gains no damage and does not break: the
    // square-root-free test screens it, the exact ratio and the gain (a log10) are computed only
    // beyond it.
    const double seen = soften ? std::max(rmax[b], 1.0) : 1.0;
    auto exceeds = [&](double sc, double tc) {  // sigma > sc or tau > tc, the brittle rule
      const double rhs_n = sc + s.fn * inv_area;
      r.tensile = rhs_n < 0 || kbend2 * dot(s.mt, s.mt) > rhs_n * rhs_n;
      const double rhs_t = tc - std::abs(s.mn) * r_over_j;
      return r.tensile || rhs_t < 0 || dot(s.ft, s.ft) > rhs_t * rhs_t * area2;
    };
    if (exceeds(c.sigma_c * (base * seen), c.tau_c * (base * seen))) {
      const double strength = rated ? base * laws::rate_strength_gain(rate[b], rate_ref, beta) : base;
      if (soften) {
        const laws::StressRatio q = laws::bond_stress_ratio(c, s, c.sigma_c * strength, c.tau_c * strength);
        rmax[b] = std::max(rmax[b], q.r);
        r.fail = laws::softening_failed(rmax[b], wsoft);
        r.tensile = q.tensile;
      } else {
        r.fail = !rated || exceeds(c.sigma_c * strength, c.tau_c * strength);
      }
    }
    r.keep = soften && !r.fail ? laws::softening_transmitted_fraction(rmax[b], wsoft) : 1.0;
    return r;
  }

  template <class R, bool Extended>
  [[gnu::always_inline]] inline void pair(long b, BondCounts& counts) const {
    using namespace lanes;
    using V3 = Vec<R>;
    using M = Mask<R>;
    constexpr int L = width<R>;
    const int *ii = &g->i[b], *jj = &g->j[b];
    const V3 xi = gather<R>(X, ii), xj = gather<R>(X, jj);
    const V3 d = xj - xi;
    const R d2 = dot(d, d);
    const M intact = BondPass::intact<R>(brk + b);
    R rsum = load<R>(&g->rsum[b]);
    const R radi = load<R>(&g->radi[b]), radj = load<R>(&g->radj[b]);
    R dist{};  // the centre distance, computed where it is needed (once)
    const bool some_broken = !all(intact);
    M grew{};  // broken lanes whose reach grew to their distance this step
    if (some_broken) {
      // A broken pair's reach grows with the distance its fragments part to, up to r_i + r_j:
      // min(r_i + r_j, max(reach, distance)). A pair bonded while overlapping starts at its
      // formation distance (setup_bonds); once apart, its fragments meet again with the full
      // overlap (before d4ec153, 2026-12-24, they could interpenetrate by the formation overlap,
      // up to 60 um on the soil, without force). The reach only grows while the spheres are apart at it, so
      // no contact force or energy jumps; where it is r_i + r_j (an exact lattice, `locked_in`) it
      // stays bit for bit.
      dist = vsqrt(d2);
      const R grown = vmin(radi + radj, vmax(rsum, dist));
      // a lane whose reach has just grown to its distance is apart (overlap 0): d2 < dist^2 may
      // still hold by the rounding of the square root, which would count a touch of no force
      // and feed its tangential history (helper-43's read); never where the reach is r_i + r_j
      grew = land(lnot(intact), land(rsum < dist, dist < radi + radj));
      rsum = sel(intact, rsum, grown);
      store<R>(&reach[b], rsum);
    }
    const M touch = land(d2 < rsum * rsum, lnot(grew));
    V3 F, Ti, Tj;
    if (any(lor(intact, touch))) {
      if (!some_broken) dist = vsqrt(d2);
      const V3 n = d * (1.0 / dist);
      const V3 vi = gather<R>(V, ii), vj = gather<R>(V, jj), wi = gather<R>(W, ii), wj = gather<R>(W, jj);
      if (any(intact)) {
        const laws::BondStateT<R> old = s->load<R>(b);
        laws::BondStateT<R> st = old;
        const R ri = dist * load<R>(&g->fi[b]), rj = dist - ri;
        // (v_j + w_j x (-r_j n)) - (v_i + w_i x (r_i n))
        const V3 vrel = (vj - vi) - cross(rj * wj + ri * wi, n);
        const V3 wrel = wj - wi;
        laws::parallel_bond_update(inc, n, vrel, wrel, st);
        M fail, tensile;
        R keep{};  // Extended: the transmitted share (1 - D) of the elastic state
        if constexpr (!Extended) {
          // breakage: -F_n/A + 2|M_t|R/J > sigma_c (tensile) or |F_t|/A + |M_n|R/J > tau_c (shear)
          const R rhs_n = c.sigma_c + st.fn * inv_area;
          tensile = lor(rhs_n < 0, kbend2 * dot(st.mt, st.mt) > rhs_n * rhs_n);
          const R rhs_t = c.tau_c - vabs(st.mn) * r_over_j;
          fail = lor(tensile, lor(rhs_t < 0, dot(st.ft, st.ft) > rhs_t * rhs_t * area2));
        } else {
          // the extensions decide one bond at a time
          fail = M{};
          tensile = M{};
          for (int k = 0; k < L; ++k)
            if (lane(intact, k)) {
              const laws::BondState sk{lane(st.fn, k), lane<R>(st.ft, k), lane(st.mn, k), lane<R>(st.mt, k)};
              const ExtendedVerdict e = extended_rule(b + k, sk, lane<R>(vrel, k), lane(dist, k));
              set_lane(fail, k, e.fail);
              set_lane(tensile, k, e.tensile);
              set_lane(keep, k, e.keep);
            }
        }
        fail = land(intact, fail);
        const M holds = land(intact, lnot(fail));
        const bool all_hold = all(holds);
        if (any(holds)) {  // the bond's force and moments on the particles
          V3 mom = st.mt + st.mn * n, ft = st.ft;
          R fn = st.fn;
          if constexpr (Extended) {
            mom = keep * mom;
            ft = keep * ft;
            fn = keep * fn;
          }
          const V3 nxf = cross(n, ft);
          F = fn * n + ft;
          Tj = mom - rj * nxf;
          Ti = -mom - ri * nxf;
          if (!all_hold) {  // zero where the bond broke or is broken
            F = sel(holds, F, V3{});
            Tj = sel(holds, Tj, V3{});
            Ti = sel(holds, Ti, V3{});
          }
        }
        // a broken bond keeps its last state
        if (all(intact)) s->store<R>(b, st);
        else
          s->store<R>(b, {sel(intact, st.fn, old.fn), sel(intact, st.ft, old.ft), sel(intact, st.mn, old.mn),
                          sel(intact, st.mt, old.mt)});
        if (any(fail))
          for (int k = 0; k < L; ++k)
            if (lane(fail, k)) {
              brk[b + k] = lane(tensile, k) ? kNewTensile : kNewShear;
              ++counts.newly;
            }
      }
      if (any(touch)) {
        V3 h = hist->load<R>(b), Fc, Tci, Tcj;
        // The force counts the overlap from the reach; the contact point lies where the spheres'
        // surfaces meet, at r - (r_i + r_j - dist) / 2 from each centre (sphere_contact's lever
        // arms r - overlap / 2, given radii reduced by half the reach's shortfall; the same radii
        // where the reach is r_i + r_j). Before d4ec153 (2026-12-24) the lever arms used the reduced overlap:
        // up to 30 um too long on the soil.
        const R shortfall = 0.5 * ((radi + radj) - rsum);
        sphere_contact(coeffs<R>(&g->hci[b]), n, rsum - dist, radi - shortfall, radj - shortfall,
                       load<R>(&g->rstar[b]), load<R>(&g->mstar[b]), vi, wi, vj, wj, dt, rs, h, Fc, Tci, Tcj);
        F = sel(touch, F + Fc, F);
        Ti = sel(touch, Ti + Tci, Ti);
        Tj = sel(touch, Tj + Tcj, Tj);
        // the history lives while the spheres touch
        hist->store<R>(b, sel(touch, h, V3{}));
        counts.touching += lanes::count(touch);
      }
    }
    if (!any(touch)) hist->store<R>(b, V3{});  // apart: no contact history (it is zero already, or ends now)
    // into the two row slots of each bond: (-F, T_i) for i, (F, T_j) for j
    static_assert(sizeof(Slot) == 6 * sizeof(double));
    double* const slots = reinterpret_cast<double*>(row);
    scatter<R>(slots, &g->si[b], -F, Ti);
    scatter<R>(slots, &g->sj[b], F, Tj);
  }
};

// Bonds b0 .. b1 - 1 in packs of P; the last few (fewer than a pack) one by one.
template <class P, bool Extended>
[[gnu::always_inline]] inline void bond_range(const BondPass& k, long b0, long b1, BondCounts& counts) {
  long b = b0;
  for (; b + lanes::width<P> <= b1; b += lanes::width<P>) k.pair<P, Extended>(b, counts);
  for (; b < b1; ++b) k.pair<double, Extended>(b, counts);
}
// Chunks of bonds that the threads share (a multiple of every pack width).
constexpr long kBondChunk = 64;
using BondRange = void (*)(const BondPass&, long, long, BondCounts&);
template <bool Extended>
void bonds_sse2(const BondPass& k, long b0, long b1, BondCounts& counts) {
  bond_range<lanes::Pack2, Extended>(k, b0, b1, counts);
}
// The same code in packs of 4 for processors with AVX2, chosen at run time: the binary still runs
// on any x86-64. Every lane computes the same IEEE operations as the SSE2 and the scalar code (the
// target does not enable FMA, and -ffp-contract=off forbids contraction anyway), so the results
// are bit-identical whichever runs. (Packs of 8 with AVX-512 were measured too, on an AMD Zen 5:
// within 3 % of AVX2 on the idle machine and slower under load, so they are not used.)
#if defined(__x86_64__)
template <bool Extended>
[[gnu::target("avx2,popcnt"), gnu::flatten]] void bonds_avx2(const BondPass& k, long b0, long b1, BondCounts& counts) {
  bond_range<lanes::Pack4, Extended>(k, b0, b1, counts);
}
#endif
// AVX2 where the processor has it, unless DEM_CORE_SIMD=sse2 (to compare the two).
template <bool Extended>
BondRange bonds_kernel() {
  static const BondRange r = [] {
#if defined(__x86_64__)
    const char* e = std::getenv("DEM_CORE_SIMD");
    if (!(e && std::string_view(e) == "sse2") && __builtin_cpu_supports("avx2")) return bonds_avx2<Extended>;
#endif
    return bonds_sse2<Extended>;
  }();
  return r;
}

// The share of each thread of a team in every loop of the step: in phase p (the loops between two
// meetings) thread k runs the stretch [cut_pk n, cut_p(k+1) n) of each loop, the same fraction of
// the particles, the bonds and the contact lists. All of them are in particle order, so a thread
// keeps the same stretch of the specimen in its cache from loop to loop and step to step. On this
// 2-core VM a cache line that moves between the cores costs about 0.7 us (an empty parallel region
// 3.1 us, a barrier 1.5 us), so data that changes core is what a second thread loses. The cuts of
// each phase follow the speed each thread measured in it: the two CPUs of the VM differ by up to
// 30 % and swap which is slower within hours, so equal shares left the faster thread spinning 35 %
// of a 2-thread step (perf), and blocks taken from a common pool moved a stolen block's particles
// and bonds to the other core every step. One cut for all phases left the threads waiting for each
// other at every meeting (the drift and the gather 15-28 % apart one way, the interactions 3 % the
// other: 5 % of a step). Every loop's result (counts, maxima) is partition-invariant and each
// element's arithmetic does not depend on its thread, so the output does not depend on the cuts.
class TeamShares {
 public:
  static constexpr int kPhases = 3;  // the drift; the interactions; the gather and kick
  // the busy time of every thread is summed over this many steps before the cuts are moved
  static constexpr int kStepsPerRebalance = 8;

  void resize(int team) {
    if (team == this->team()) return;
    nt = team;
    cut.assign(static_cast<std::size_t>(kPhases * (team + 1)), 0.0);
    for (int p = 0; p < kPhases; ++p)
      for (int k = 0; k <= team; ++k) cut_of(p, k) = static_cast<double>(k) / team;
    busy = std::make_unique<Busy[]>(static_cast<std::size_t>(team));
  }
  int team() const { return nt; }
  // where thread k's stretch of a loop of n iterations in phase p begins (k = team: its end)
  long begin(int phase, long n, int k) const {
    if (k <= 0) return 0;
    if (k >= team()) return n;
    return std::clamp(std::lround(cut[index(phase, k)] * static_cast<double>(n)), 0L, n);
  }
  void add_busy(int k, int phase, double seconds) { busy[static_cast<std::size_t>(k)].seconds[phase] += seconds; }

  // Called once per step by the master: every kStepsPerRebalance steps, in each phase each share
  // moves halfway towards the share that would have made the threads' busy times equal (share over
  // busy time is the thread's speed). Halfway, and over several steps, so that one step in which
  // the host preempted a thread does not throw the balance the other way.
  void end_step() {
    if (team() < 2 || ++steps < kStepsPerRebalance) return;
    steps = 0;
    for (int p = 0; p < kPhases; ++p) rebalance(p);
    for (int k = 0; k < team(); ++k) busy[static_cast<std::size_t>(k)] = {};
  }

 private:
  struct alignas(64) Busy {
    double seconds[kPhases] = {};  // each thread writes its own cache line
  };
  std::size_t index(int phase, int k) const { return static_cast<std::size_t>(phase * (nt + 1) + k); }
  double& cut_of(int phase, int k) { return cut[index(phase, k)]; }
  void rebalance(int p) {
    double total = 0;
    for (int k = 0; k < nt; ++k) {
      const double secs = busy[static_cast<std::size_t>(k)].seconds[p];
      if (!(secs > 0)) return;  // a thread without work in this phase (tiny loops): keep the cuts
      total += (cut_of(p, k + 1) - cut_of(p, k)) / secs;
    }
    const double floor = 0.1 / nt;  // no thread is starved on one bad reading
    double c = 0;
    std::vector<double> next(static_cast<std::size_t>(nt) + 1, 0.0);
    for (int k = 0; k < nt; ++k) {
      const double share = cut_of(p, k + 1) - cut_of(p, k);
      const double speed = share / busy[static_cast<std::size_t>(k)].seconds[p];
      c += std::max(0.5 * share + 0.5 * speed / total, floor);
      next[static_cast<std::size_t>(k) + 1] = c;
    }
    for (int k = 1; k < nt; ++k) cut_of(p, k) = next[static_cast<std::size_t>(k)] / c;
  }
  int nt = 1;
  std::vector<double> cut = std::vector<double>(2 * kPhases, 0.0);
  std::unique_ptr<Busy[]> busy = std::make_unique<Busy[]>(1);
  int steps = 0;
};

// A loop over [0, n) whose iterations are independent: body(i0, i1) -> T, the results of the
// threads' stretches combined in thread order by op.
template <class T, class Op, class Body>
struct RangeLoop {
  struct alignas(64) Part {
    T value;  // each thread writes its own cache line
  };
  RangeLoop(long n_, T init_, Op op_, Body body_) : n(n_), init(init_), op(op_), body(std::move(body_)) {}
  RangeLoop(const RangeLoop&) = delete;  // `part` may point into the object itself
  RangeLoop& operator=(const RangeLoop&) = delete;

  long n;
  T init;
  Op op;
  Body body;
  int threads = 1;
  std::unique_ptr<Part[]> team_parts;
  Part solo{};             // one thread's part: no allocation in a 1-thread step
  Part* part = nullptr;    // set by prepare()

  void prepare(int team) {
    threads = team;
    if (team > 1) {
      team_parts = std::make_unique<Part[]>(static_cast<std::size_t>(team));
      part = team_parts.get();
    } else {
      part = &solo;
    }
  }
  void run(const TeamShares& shares, int phase, int self) {
    part[static_cast<std::size_t>(self)].value = body(shares.begin(phase, n, self), shares.begin(phase, n, self + 1));
  }
  void run_alone() { part[0].value = body(0L, n); }
  T result() const {
    T r = init;
    for (int k = 0; k < threads; ++k) r = op(r, part[static_cast<std::size_t>(k)].value);
    return r;
  }
};
template <class T, class Op, class Body>
RangeLoop<T, Op, Body> range_loop(long n, T init, Op op, Body body) {
  return RangeLoop<T, Op, Body>(n, init, op, std::move(body));
}

// A meeting between two groups of loops in run_together: every thread arrives before any goes on
// (the loops after it read what the loops before it wrote). It spins first: on this VM a system
// call costs 1.4 us and libgomp's barrier makes one (a futex wake) every time, so an OpenMP barrier
// costs 1.5 us and a parallel region 3.1 us, and this meeting 0.6 us for two threads. After kSpins
// looks (about 4.5 ms here, as libgomp spins before it sleeps) a waiting thread sleeps until the
// round changes (a futex, woken only if someone sleeps). On a busy machine a short spin is worse:
// the sleeper loses its CPU to other processes, and the straw shear on 2 threads took 21-30 s
// (spinning 45 us, or yielding) against 11-13 s (this) and 12-17 s (libgomp's barriers).
class Meeting {
 public:
  static constexpr int kSpins = 100000;
  void arrive(int team) {
    const unsigned round = generation.load(std::memory_order_acquire);
    if (arrived.fetch_add(1, std::memory_order_acq_rel) + 1 == team) {
      arrived.store(0, std::memory_order_relaxed);  // before the release: the next round starts at 0
      generation.store(round + 1, std::memory_order_release);
      generation.notify_all();
      return;
    }
    for (int spins = 0; spins < kSpins; ++spins) {
      if (generation.load(std::memory_order_acquire) != round) return;
      pause();
    }
    generation.wait(round, std::memory_order_acquire);
  }
  // as a loop of run_together
  void prepare(int) {}
  int result() const { return 0; }

 private:
  static void pause() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }
  alignas(64) std::atomic<int> arrived{0};
  alignas(64) std::atomic<unsigned> generation{0};
};
template <class L>
constexpr bool is_meeting = std::is_same_v<std::remove_cvref_t<L>, Meeting>;

// A meeting after which the team goes on with the loops that follow only if pass() holds. Every
// thread evaluates pass() itself, from what the loops before the meeting wrote, so all take the same
// way without meeting again; pass() must only read.
template <class Pass>
struct Gate {
  static constexpr bool is_gate = true;
  explicit Gate(Pass p) : pass(std::move(p)) {}
  Pass pass;
  Meeting meeting;
  bool open = true;  // after run_together: whether the loops after the gate ran
  void prepare(int) {}
  int result() const { return 0; }
};
template <class L>
constexpr bool is_gate = requires { std::remove_cvref_t<L>::is_gate; };
template <class L>
bool gate_open(const L& loop) {
  if constexpr (is_gate<L>) return loop.open;
  else return true;
}

// Independent loops run by one team in one parallel region: a thread that is done with its stretch
// of one loop goes on to its stretch of the next without waiting (the loops write disjoint
// outputs), so the team meets at one barrier instead of one per loop; a Meeting among the loops
// holds everyone until all are done with the loops before it. Each thread's busy time (its loops,
// not its waits) goes to the shares. With one thread each loop is one call (entering an OpenMP
// region costs ~1.2 us even with one thread). Returns each loop's combined result.
template <class... L>
auto run_together(TeamShares& shares, int first_phase, int threads, L&&... loops) {
  (loops.prepare(std::max(threads, 1)), ...);
  bool go = true;  // false after a gate that did not pass
  if (threads <= 1) {
    auto alone = [&go](auto& loop) {
      if (!go) return;
      if constexpr (is_gate<decltype(loop)>) go = loop.open = loop.pass();
      else if constexpr (!is_meeting<decltype(loop)>) loop.run_alone();
    };
    (alone(loops), ...);
    return std::tuple{loops.result()...};
  }
  shares.resize(threads);
#pragma omp parallel num_threads(threads) firstprivate(go)
  {
    const int self = omp_get_thread_num(), got = omp_get_num_threads();
    int phase = first_phase;
    auto run = [&](auto& loop) {
      if (!go) return;
      if constexpr (is_meeting<decltype(loop)>) {
        loop.arrive(got);
        ++phase;
      } else if constexpr (is_gate<decltype(loop)>) {
        loop.meeting.arrive(got);
        go = loop.pass();
        if (self == 0) loop.open = go;
        ++phase;
      } else {
        const auto t0 = std::chrono::steady_clock::now();
        // a team smaller than asked for (OMP_THREAD_LIMIT, OMP_DYNAMIC) still runs every stretch
        for (int k = self; k < threads; k += got) loop.run(shares, phase, k);
        if (got == threads) shares.add_busy(self, phase, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      }
    };
    (run(loops), ...);
  }
  return std::tuple{loops.result()...};
}

// All pairs i<j with |x_i - x_j| < cut_i + cut_j + extra, by a cell list; sorted by (i, j). The
// grid spans the particles not marked in `outside` (debris far off would otherwise stretch it, and
// the cap on its size would coarsen it for all); the marked ones fall into its boundary cells.
// Clamping to the grid never moves two points farther apart, so neighbours stay in adjacent cells.
void find_pairs(const std::vector<Vec3>& x, const std::vector<double>& cut, double extra, std::vector<int>& pi,
                std::vector<int>& pj, const std::vector<uint8_t>* outside = nullptr) {
  pi.clear();
  pj.clear();
  const std::size_t n = x.size();
  if (n < 2) return;
  auto spans = [&](std::size_t i) { return !outside || outside->size() != n || !(*outside)[i]; };
  std::size_t first = 0;
  while (first < n && !spans(first)) ++first;
  if (first == n) {  // every particle marked: the grid spans them all
    outside = nullptr;
    first = 0;
  }
  Vec3 lo = x[first], hi = x[first];
  double cmax = 0;
  for (std::size_t i = 0; i < n; ++i) {
    cmax = std::max(cmax, cut[i]);
    if (!spans(i)) continue;
    lo = {std::min(lo.x, x[i].x), std::min(lo.y, x[i].y), std::min(lo.z, x[i].z)};
    hi = {std::max(hi.x, x[i].x), std::max(hi.y, x[i].y), std::max(hi.z, x[i].z)};
  }
  double h = 2 * cmax + extra;
  // in double before the cast: an exploded (finite but huge) system must not overflow an int
  auto dims = [&](double hh, int k) { return std::max(1, static_cast<int>(std::min((hi[k] - lo[k]) / hh, 1e9)) + 1); };
  // cap the number of cells (a scattered or exploded system must not allocate a huge grid)
  while (static_cast<double>(dims(h, 0)) * dims(h, 1) * dims(h, 2) > 8.0 * static_cast<double>(n) + 1000) h *= 1.5;
  const int nx = dims(h, 0), ny = dims(h, 1), nz = dims(h, 2);
  const std::size_t ncell = static_cast<std::size_t>(nx) * ny * nz;
  auto cell_of = [&](const Vec3& p, int& cx, int& cy, int& cz) {
    auto along = [&](double d, int cells) { return static_cast<int>(std::clamp(d / h, 0.0, cells - 1.0)); };
    cx = along(p.x - lo.x, nx);
    cy = along(p.y - lo.y, ny);
    cz = along(p.z - lo.z, nz);
  };
  std::vector<int> start(ncell + 1, 0), order(n);
  std::vector<std::size_t> pc(n);
  for (std::size_t i = 0; i < n; ++i) {
    int cx, cy, cz;
    cell_of(x[i], cx, cy, cz);
    pc[i] = (static_cast<std::size_t>(cz) * ny + cy) * nx + cx;
    ++start[pc[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) start[c + 1] += start[c];
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order[fill[pc[i]]++] = static_cast<int>(i);
  }
  std::vector<int> found;
  for (std::size_t i = 0; i < n; ++i) {
    int cx, cy, cz;
    cell_of(x[i], cx, cy, cz);
    found.clear();
    for (int dz = -1; dz <= 1; ++dz) {
      const int z = cz + dz;
      if (z < 0 || z >= nz) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        const int y = cy + dy;
        if (y < 0 || y >= ny) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = cx + dx;
          if (xx < 0 || xx >= nx) continue;
          const std::size_t c = (static_cast<std::size_t>(z) * ny + y) * nx + xx;
          for (int k = start[c]; k < start[c + 1]; ++k) {
            const int j = order[k];
            if (j <= static_cast<int>(i)) continue;
            const Vec3 d = x[j] - x[i];
            const double rc = cut[i] + cut[j] + extra;
            if (dot(d, d) < rc * rc) found.push_back(j);
          }
        }
      }
    }
    std::sort(found.begin(), found.end());
    for (int j : found) {
      pi.push_back(static_cast<int>(i));
      pj.push_back(j);
    }
  }
}

// CSR of (slot << 1 | side) per particle, in slot order: the gather order is fixed.
void build_csr(std::size_t n, const std::vector<int>& a, const std::vector<int>* b, std::vector<int>& off,
               std::vector<int>& idx) {
  off.assign(n + 1, 0);
  for (std::size_t k = 0; k < a.size(); ++k) {
    ++off[a[k] + 1];
    if (b) ++off[(*b)[k] + 1];
  }
  for (std::size_t i = 0; i < n; ++i) off[i + 1] += off[i];
  idx.assign(off[n], 0);
  std::vector<int> fill(off.begin(), off.end() - 1);
  for (std::size_t k = 0; k < a.size(); ++k) {
    idx[fill[a[k]]++] = static_cast<int>(k << 1);
    if (b) idx[fill[(*b)[k]]++] = static_cast<int>((k << 1) | 1);
  }
}
}  // namespace

void Material::validate() const {
  if (!(density > 0)) throw InputError(fmt::format("material '{}': density must be > 0 (got {})", name, density));
  if (!(shear_modulus > 0))
    throw InputError(fmt::format("material '{}': shear modulus must be > 0 (got {})", name, shear_modulus));
  if (!(poisson_ratio > -1 && poisson_ratio < 0.5))
    throw InputError(fmt::format("material '{}': Poisson's ratio must be in (-1, 0.5) (got {})", name, poisson_ratio));
}
void PairProperties::validate() const {
  if (!(restitution > 0 && restitution <= 1))
    throw InputError(fmt::format("restitution must be in (0, 1] (got {})", restitution));
  if (!(static_friction >= 0)) throw InputError(fmt::format("static friction must be >= 0 (got {})", static_friction));
  if (!(rolling_friction >= 0)) throw InputError(fmt::format("rolling friction must be >= 0 (got {})", rolling_friction));
}
void BondParameters::validate() const {
  if (!(normal_stiffness > 0)) throw InputError(fmt::format("bond normal stiffness must be > 0 N/m^3 (got {})", normal_stiffness));
  if (!(tangential_stiffness > 0))
    throw InputError(fmt::format("bond tangential stiffness must be > 0 N/m^3 (got {})", tangential_stiffness));
  if (!(critical_normal_stress > 0))
    throw InputError(fmt::format("bond critical normal stress must be > 0 Pa (got {})", critical_normal_stress));
  if (!(critical_tangential_stress > 0))
    throw InputError(fmt::format("bond critical tangential stress must be > 0 Pa (got {})", critical_tangential_stress));
  if (!(radius > 0)) throw InputError(fmt::format("bond radius must be > 0 (got {} m)", radius));
  if (!(strength_weibull_modulus >= 0 && std::isfinite(strength_weibull_modulus)))
    throw InputError(fmt::format("bond strength_weibull_modulus must be >= 0 (0: off; got {})", strength_weibull_modulus));
  if (!(softening_ratio >= 0 && std::isfinite(softening_ratio)))
    throw InputError(fmt::format("bond softening_ratio must be >= 0 (got {})", softening_ratio));
  if (!(rate_sensitivity >= 0 && std::isfinite(rate_sensitivity)))
    throw InputError(fmt::format("bond rate_sensitivity must be >= 0 (got {})", rate_sensitivity));
  if (!(reference_rate > 0 && std::isfinite(reference_rate)))
    throw InputError(fmt::format("bond reference_rate must be > 0 1/s (got {})", reference_rate));
  if (!(rate_filter_time >= 0 && std::isfinite(rate_filter_time)))
    throw InputError(fmt::format("bond rate_filter_time must be >= 0 s (got {})", rate_filter_time));
}
void SimulationOptions::validate() const {
  if (!(time_step >= 0)) throw InputError(fmt::format("time step must be >= 0 (got {} s)", time_step));
  if (!(time_step_safety > 0 && time_step_safety <= 1))
    throw InputError(fmt::format("time step safety factor must be in (0, 1] (got {})", time_step_safety));
  if (!(local_damping >= 0 && local_damping < 1))
    throw InputError(fmt::format("local damping must be in [0, 1) (got {})", local_damping));
  if (!(speed_scale > 0)) throw InputError(fmt::format("speed scale must be > 0 (got {})", speed_scale));
  if (!(mass_scale > 0)) throw InputError(fmt::format("mass scale must be > 0 (got {})", mass_scale));
  if (threads < 0) throw InputError(fmt::format("threads must be >= 0 (got {})", threads));
  if (!(skin >= 0)) throw InputError(fmt::format("skin must be >= 0 (got {})", skin));
}

struct Simulation::Impl {
  SimulationOptions opt;
  int nthreads = 1;
  // material parameters
  std::vector<Material> mats;
  std::vector<PairProperties> pair_props;
  std::vector<laws::HertzCoeffs> hc;  // nm x nm
  // per-particle state
  std::vector<Vec3> x, v, w, f, t, fext, xref;
  std::vector<double> rad, crad, m, minv, inertia, iinv, mphys;
  std::vector<int> mat;
  std::vector<uint8_t> fixt, fixr;
  std::vector<int> fixed_list;
  bool has_fext = false;
  // bonds
  BondParameters bp;
  laws::BondCoeffs bc;
  bool bonds_pending = false, have_bonds = false;
  double bond_time = 0;
  std::vector<int> bi, bj;
  BondStates bs;
  std::vector<uint8_t> broken;
  std::vector<int> boff, bidx;  // per particle: its bonds (bond << 1 | side), in bond order
  BondConstants bg;             // per-bond constants (ends, row slots, lever fraction, contact R*, m*)
  std::vector<Slot> brow;       // per particle row (boff): force and torque from each bonded pair
  Vec3Columns bxi;              // Hertz-Mindlin tangential history of bonded pairs in contact
  std::size_t nbroken = 0;
  std::vector<BondBreak> breaks;
  // bond extensions (BondParameters::extended()); each array exists only while its option is on
  bool bext = false;
  std::vector<double> bstr;   // Weibull strength factor of each bond (mean 1)
  std::vector<double> brmax;  // softening: history maximum of the elastic stress ratio
  std::vector<double> brate;  // rate-dependent strength: filtered physical deformation rate, 1/s
  std::mt19937_64 strength_rng;
  // contact pairs without a bond (Verlet list) with their history
  std::vector<int> pi, pj;
  std::vector<Vec3> pxi;
  std::vector<uint8_t> pact;
  std::vector<int> poff, pidx, ppos;  // ppos[2p + side]: the pair's slot in the particle's row
  std::vector<Slot> prow;
  std::size_t ncontacts = 0;
  // walls and wall-contact candidates
  std::vector<WallSpec> walls;
  std::vector<WallState> wstate;
  std::vector<Vec3> woff, woff_ref;
  std::vector<int> cp, cw;
  std::vector<Vec3> cxi, cF, cT, cpt;
  std::vector<uint8_t> cact;
  std::vector<int> coff, cidx;
  // lone particles (see find_lone): each with its gap to everything else at the last rebuild
  std::vector<int> lone;
  std::vector<double> lone_gap;
  std::vector<uint8_t> is_lone;
  // run state
  double skin = 0;
  bool prepared = false;
  TimeStepInfo ts;
  double time = 0;
  long nstep = 0;
  double work = 0, e0 = 0, pe0 = 0;
  long rebuilds = 0;

  int threads_for(std::size_t n) const { return n > 512 ? nthreads : 1; }
  TeamShares shares;  // each thread's stretch of every loop, adapted to the threads' speeds

  // Threads that migrate between cores lose their caches every few steps (measured here: 2 threads
  // 1.3x faster than 1 unbound, 1.65x bound). Unless the user chose a binding (OMP_PROC_BIND,
  // GOMP_CPU_AFFINITY), each OpenMP thread of the pool is bound once to one CPU of the process's
  // affinity mask; the pool's threads persist between parallel regions.
  static void pin_threads(int n) {
    // once per process (the first multi-threaded simulation's team); atomic: evaluations may be
    // prepared on several application threads at once
    static std::atomic<bool> done{false};
    if (n <= 1 || std::getenv("OMP_PROC_BIND") || std::getenv("GOMP_CPU_AFFINITY") || std::getenv("DEM_CORE_NO_PIN")) return;
    if (done.exchange(true)) return;
    cpu_set_t allowed;
    if (sched_getaffinity(0, sizeof allowed, &allowed) != 0 || CPU_COUNT(&allowed) < n) return;
    std::vector<int> cpus;
    for (int c = 0; c < CPU_SETSIZE; ++c)
      if (CPU_ISSET(c, &allowed)) cpus.push_back(c);
#pragma omp parallel num_threads(n)
    {
      cpu_set_t one;
      CPU_ZERO(&one);
      CPU_SET(cpus[static_cast<std::size_t>(omp_get_thread_num()) % cpus.size()], &one);
      pthread_setaffinity_np(pthread_self(), sizeof one, &one);
    }
  }

  void check_particle(int i) const {
    if (i < 0 || static_cast<std::size_t>(i) >= x.size()) throw InputError(fmt::format("no particle {}", i));
  }

  void prepare() {
    opt.validate();
    nthreads = opt.threads > 0 ? opt.threads : omp_get_max_threads();
    pin_threads(nthreads);
    if (x.empty()) throw InputError("the simulation has no particles");
    const std::size_t nm = mats.size();
    for (const auto& mm : mats) mm.validate();
    hc.assign(nm * nm, {});
    for (std::size_t a = 0; a < nm; ++a)
      for (std::size_t b = 0; b < nm; ++b) {
        pair_props[a * nm + b].validate();
        hc[a * nm + b] = laws::hertz_coeffs(mats[a], mats[b], pair_props[a * nm + b]);
      }
    const std::size_t n = x.size();
    m.resize(n); minv.resize(n); inertia.resize(n); iinv.resize(n); mphys.resize(n);
    double rmin = std::numeric_limits<double>::max();
    for (std::size_t i = 0; i < n; ++i) {
      const double vol = 4.0 / 3.0 * std::numbers::pi * rad[i] * rad[i] * rad[i];
      mphys[i] = mats[mat[i]].density * vol;
      m[i] = mphys[i] * opt.mass_scale;
      minv[i] = 1.0 / m[i];
      inertia[i] = 0.4 * m[i] * rad[i] * rad[i];
      iinv[i] = 1.0 / inertia[i];
      rmin = std::min(rmin, rad[i]);
    }
    skin = opt.skin > 0 ? opt.skin : 0.3 * rmin;
    fixed_list.clear();
    for (std::size_t i = 0; i < n; ++i)
      if (fixt[i]) fixed_list.push_back(static_cast<int>(i));
    has_fext = std::any_of(fext.begin(), fext.end(), [](const Vec3& a) { return dot(a, a) > 0; });
    for (const auto& wl : walls)
      if (wl.material < 0 || static_cast<std::size_t>(wl.material) >= nm)
        throw InputError(fmt::format("wall '{}': unknown material index {}", wl.name, wl.material));
    if (have_bonds) bp.validate();
    bc = laws::bond_coeffs(bp);
    f.assign(n, {});
    t.assign(n, {});
    if (bonds_pending && bond_time <= time) form_bonds();
    setup_bonds();
    build_neighbours();
    compute_time_step();
    prepared = true;
    const Energy e = energy();
    e0 = e.total();
    pe0 = potential();
    // forces of the initial state, so that the first half-kick uses them
    compute_forces();
  }

  void form_bonds() {
    bonds_pending = false;
    std::vector<int> a, b;
    find_pairs(x, crad, 0.0, a, b);
    std::set<std::pair<int, int>> existing;
    for (std::size_t k = 0; k < bi.size(); ++k) existing.insert({bi[k], bj[k]});
    for (std::size_t k = 0; k < a.size(); ++k) {
      if (existing.count({a[k], b[k]})) continue;
      bi.push_back(a[k]);
      bj.push_back(b[k]);
    }
    if (prepared) {
      setup_bonds();
      build_neighbours();  // the newly bonded pairs leave the contact list (with their history)
      compute_time_step();
    }
  }

  // Bond arrays, per-particle rows and per-bond constants (after the bond list changed).
  void setup_bonds() {
    const std::size_t nb = bi.size(), n = x.size(), nm = mats.size();
    const std::size_t formed_before = bg.rsum.size();  // their reach is kept (the bond kernel grows it)
    bs.resize(nb);
    broken.resize(nb, kIntact);
    bxi.resize(nb);
    build_csr(n, bi, &bj, boff, bidx);
    brow.assign(static_cast<std::size_t>(boff[n]), {});
    bg.resize(nb);
    // A pair bonded in the generated packing while its spheres overlap (a jittered lattice) is at
    // rest at that distance: its contact counts the overlap from there, so the bond, formed
    // unloaded, is not pulled by a repulsion present from the start (examples/soil_aggregate at
    // its calibrated bonds, untouched by the platens: 137 of 6305 bonds broke in 10 steps). Apart
    // at formation, or closer only by round-off (an exact lattice: 1e-9 of the radii, as the
    // lattice spacing check), the reach is r_i + r_j. So it is for bonds formed after the first
    // step (bonds.formation_time_s > 0): the packing has moved, and an overlap then is a contact
    // carrying load (settled, compacted), which keeps its force. (bonds.initial_overlap =
    // "locked_in" keeps the generated overlaps' repulsion too: Potyondy & Cundall's locked-in
    // forces, the engine before 6c4112f, whose figures examples/rice_straw was measured with.)
    const bool at_generated_rest = !bp.locked_in_overlap && nstep == 0;
    for (std::size_t b = formed_before; b < nb; ++b) {
      const double rs = rad[bi[b]] + rad[bj[b]], d0 = norm(x[bj[b]] - x[bi[b]]);
      bg.rsum[b] = at_generated_rest && d0 < rs * (1 - 1e-9) ? d0 : rs;
    }
    for (std::size_t b = 0; b < nb; ++b) {
      const int i = bi[b], j = bj[b];
      bg.i[b] = i;
      bg.j[b] = j;
      bg.radi[b] = rad[i];
      bg.radj[b] = rad[j];
      bg.fi[b] = rad[i] / (rad[i] + rad[j]);
      bg.rstar[b] = rad[i] * rad[j] / (rad[i] + rad[j]);
      bg.mstar[b] = mphys[i] * mphys[j] / (mphys[i] + mphys[j]);
      bg.hci[b] = static_cast<int>(mat[i] * nm + mat[j]);
    }
    for (int k = 0; k < boff[n]; ++k) {
      const int e = bidx[k];
      if (e & 1) bg.sj[e >> 1] = k;
      else bg.si[e >> 1] = k;
    }
    setup_bond_extensions();
  }

  // Per-bond arrays of the bond extensions, sized to the bond list, allocated only for the options
  // that are on. The Weibull factors are drawn serially in bond order from one mt19937_64 stream
  // seeded with strength_seed (the engine's output is fixed by the standard): the same bonds and
  // seed give the same factors whatever the thread count; bonds formed later continue the stream.
  void setup_bond_extensions() {
    const std::size_t nb = bi.size();
    bext = bp.extended();
    if (bp.strength_weibull_modulus > 0) {
      if (bstr.empty()) strength_rng.seed(bp.strength_seed);
      const std::size_t old = bstr.size();
      bstr.resize(nb);
      for (std::size_t b = old; b < nb; ++b)
        bstr[b] = laws::weibull_unit_mean(laws::unit_open(strength_rng()), bp.strength_weibull_modulus);
    }
    if (bp.softening_ratio > 0) brmax.resize(nb, 0.0);
    if (bp.rate_sensitivity > 0) brate.resize(nb, 0.0);
  }
  // The share of its elastic forces that bond b transmits (1 - D; 1 unless it is softening).
  double bond_transmitted_fraction(std::size_t b) const {
    if (!(bp.softening_ratio > 0) || b >= brmax.size()) return 1.0;
    return laws::softening_transmitted_fraction(brmax[b], bp.softening_ratio);
  }

  // The bond between i < j, or -1.
  int bond_between(int i, int j) const {
    if (boff.empty()) return -1;
    for (int k = boff[i]; k < boff[i + 1]; ++k) {
      const int b = bidx[k] >> 1;
      if (bi[b] == i && bj[b] == j) return b;
    }
    return -1;
  }

  void compute_time_step() {
    const std::size_t n = x.size();
    double ray = std::numeric_limits<double>::max();
    for (std::size_t i = 0; i < n; ++i) {
      const Material& mm = mats[mat[i]];
      ray = std::min(ray, laws::rayleigh_time_step(rad[i], mm.density * opt.mass_scale, mm.shear_modulus, mm.poisson_ratio));
    }
    // Bond modes: by Gershgorin, the largest eigenfrequency of a particle's bonded neighbourhood
    // satisfies w^2 <= 2 sum(k)/m; the critical step of velocity Verlet is 2/w.
    double wn = 0, wt = 0, wb = 0, wtw = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (fixt[i] && fixr[i]) continue;
      double kn = 0, kt = 0, kb = 0, ktw = 0;
      for (int k = boff[i]; k < boff[i + 1]; ++k) {
        const int b = bidx[k] >> 1;
        if (broken[b]) continue;
        const int o = (bidx[k] & 1) ? bi[b] : bj[b];
        const double dist = norm(x[o] - x[i]);
        const double arm = dist * rad[i] / (rad[i] + rad[o]);
        kn += bc.kn;
        kt += bc.kt;
        kb += bc.kb + bc.kt * arm * arm;  // bending spring plus the tangential spring on its arm
        ktw += bc.ktw;
      }
      if (!fixt[i]) {
        wn = std::max(wn, 2 * kn * minv[i]);
        wt = std::max(wt, 2 * kt * minv[i]);
      }
      if (!fixr[i]) {
        wb = std::max(wb, 2 * kb * iinv[i]);
        wtw = std::max(wtw, 2 * ktw * iinv[i]);
      }
    }
    auto lim = [](double w2) { return w2 > 0 ? 2.0 / std::sqrt(w2) : std::numeric_limits<double>::infinity(); };
    ts.modes = {{"rayleigh", ray}, {"bond_normal", lim(wn)}, {"bond_tangential", lim(wt)},
                {"bond_bending", lim(wb)}, {"bond_twisting", lim(wtw)}};
    auto best = std::min_element(ts.modes.begin(), ts.modes.end(),
                                 [](const TimeStepMode& a, const TimeStepMode& b) { return a.limit < b.limit; });
    ts.stable_limit = best->limit;
    ts.mode = best->name;
    if (opt.time_step > 0) {
      if (opt.time_step > ts.stable_limit && !opt.allow_unstable_time_step)
        throw InputError(fmt::format("time step override {:.6g} s is above the stable limit {:.6g} s set by mode {}",
                                     opt.time_step, ts.stable_limit, ts.mode));
      ts.dt = opt.time_step;
    } else {
      ts.dt = opt.time_step_safety * ts.stable_limit;
    }
  }

  // Whether the neighbour and wall lists still hold every pair and wall contact that can touch
  // (Verlet): no two particles that were not listed can have closed their gap. For the particles
  // in general the gap is the skin (pairs farther apart than their radii and the skin at the rebuild
  // are not listed): 2 x the largest displacement must stay below it, and the largest displacement
  // plus the walls' motion. A lone particle p has its own gap G_p to everything (find_lone): it and
  // any partner have moved at most |d_p| + max(D, wall motion), which must stay below G_p. Debris
  // thrown off the straw at 130 m/s (scaled) rebuilt the lists every 2-4 steps before, 38 % of the
  // straw shear's time; with its own gap, which grows as it flies, a few times in all.
  bool lists_hold(double moved_regular, double wall_moved) const {
    if (2 * moved_regular > skin || moved_regular + wall_moved > skin) return false;
    double moved_all = moved_regular, room = std::numeric_limits<double>::max();
    for (std::size_t k = 0; k < lone.size(); ++k) {
      const double d = norm(x[lone[k]] - xref[lone[k]]);
      if (std::isnan(d)) return false;  // the rebuild stops the run
      moved_all = std::max(moved_all, d);
      room = std::min(room, lone_gap[k] - d);
    }
    return std::max(moved_all, wall_moved) < room;
  }

  // A lone particle: listed with no particle and no wall, without intact bonds (debris; a particle
  // of the bonded body moves with it), not fixed, and with a gap G_p to every other particle and
  // wall larger than the skin. G_p is a lower bound of its distance to the others' surfaces (the box
  // around the other particles' spheres, each other lone particle, each wall) minus its radius.
  // Above kMaxLone candidates (a loose granular flow) every particle counts as regular.
  static constexpr std::size_t kMaxLone = 64;
  void find_lone() {
    const std::size_t n = x.size();
    lone.clear();
    lone_gap.clear();
    is_lone.assign(n, 0);
    std::vector<int> cand;
    for (std::size_t i = 0; i < n; ++i)
      if (!fixt[i] && poff[i + 1] == poff[i] && coff[i + 1] == coff[i] && !has_intact_bond(i)) cand.push_back(static_cast<int>(i));
    if (cand.empty() || cand.size() > kMaxLone) return;
    std::vector<uint8_t> is_cand(n, 0);
    for (int p : cand) is_cand[p] = 1;
    Vec3 lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(), std::numeric_limits<double>::max()};
    Vec3 hi = -1.0 * lo;
    for (std::size_t i = 0; i < n; ++i) {
      if (is_cand[i]) continue;
      const Vec3 r{rad[i], rad[i], rad[i]};
      lo = {std::min(lo.x, x[i].x - r.x), std::min(lo.y, x[i].y - r.y), std::min(lo.z, x[i].z - r.z)};
      hi = {std::max(hi.x, x[i].x + r.x), std::max(hi.y, x[i].y + r.y), std::max(hi.z, x[i].z + r.z)};
    }
    for (int p : cand) {
      const Vec3 q = x[p];
      const Vec3 out{std::max({lo.x - q.x, 0.0, q.x - hi.x}), std::max({lo.y - q.y, 0.0, q.y - hi.y}),
                     std::max({lo.z - q.z, 0.0, q.z - hi.z})};
      double gap = lo.x <= hi.x ? norm(out) - rad[p] : std::numeric_limits<double>::max();  // no regular particle
      for (int o : cand)
        if (o != p) gap = std::min(gap, norm(x[o] - q) - rad[o] - rad[p]);
      for (std::size_t k = 0; k < walls.size(); ++k) gap = std::min(gap, -laws::wall_hit(walls[k], q - woff[k], rad[p]).overlap);
      if (!(gap > skin)) continue;
      lone.push_back(p);
      lone_gap.push_back(gap);
      is_lone[p] = 1;
    }
  }

  bool has_intact_bond(std::size_t i) const {
    for (int k = boff[i]; k < boff[i + 1]; ++k)
      if (!broken[static_cast<std::size_t>(bidx[k] >> 1)]) return true;
    return false;
  }

  void build_neighbours() {
    // A blow-up between two checks moves particles past the skin and brings the rebuild here first;
    // a non-finite position would index outside the cell grid.
    if (prepared && !std::all_of(x.begin(), x.end(), [](const Vec3& p) { return std::isfinite(p.x + p.y + p.z); }))
      blow_up("non-finite positions (NaN or infinity)");
    ++rebuilds;
    const std::size_t n = x.size();
    // particle pairs, keeping the tangential history of pairs that persist (both lists sorted)
    std::vector<int> ni, nj;
    find_pairs(x, rad, skin, ni, nj, &is_lone);
    // bonded pairs (intact or broken) are handled by the bond kernel, contact included
    if (!bi.empty()) {
      std::size_t keep = 0;
      for (std::size_t a = 0; a < ni.size(); ++a)
        if (bond_between(ni[a], nj[a]) < 0) {
          ni[keep] = ni[a];
          nj[keep] = nj[a];
          ++keep;
        }
      ni.resize(keep);
      nj.resize(keep);
      for (std::size_t b = 0; b < pi.size(); ++b) {  // pairs bonded since the last rebuild keep their history
        const int bb = bond_between(pi[b], pj[b]);
        if (bb >= 0 && pact[b]) bxi.set(bb, pxi[b]);
      }
    }
    std::vector<Vec3> nxi(ni.size());
    std::vector<uint8_t> nact(ni.size(), 0);
    for (std::size_t a = 0, b = 0; a < ni.size() && b < pi.size();) {
      if (pi[b] < ni[a] || (pi[b] == ni[a] && pj[b] < nj[a])) {
        ++b;
      } else if (pi[b] == ni[a] && pj[b] == nj[a]) {
        nxi[a] = pxi[b];
        nact[a] = pact[b];
        ++a; ++b;
      } else {
        ++a;
      }
    }
    pi.swap(ni); pj.swap(nj); pxi.swap(nxi); pact.swap(nact);
    build_csr(n, pi, &pj, poff, pidx);
    prow.assign(pidx.size(), {});
    ppos.assign(pidx.size(), 0);
    for (std::size_t k = 0; k < pidx.size(); ++k) ppos[pidx[k]] = static_cast<int>(k);
    // wall candidates, sorted by (particle, wall)
    std::vector<int> np, nw;
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t k = 0; k < walls.size(); ++k) {
        const laws::WallHit h = laws::wall_hit(walls[k], x[i] - woff[k], rad[i] + skin);
        if (h.overlap > 0) {
          np.push_back(static_cast<int>(i));
          nw.push_back(static_cast<int>(k));
        }
      }
    std::vector<Vec3> ncxi(np.size());
    std::vector<uint8_t> ncact(np.size(), 0);
    for (std::size_t a = 0, b = 0; a < np.size() && b < cp.size();) {
      if (cp[b] < np[a] || (cp[b] == np[a] && cw[b] < nw[a])) {
        ++b;
      } else if (cp[b] == np[a] && cw[b] == nw[a]) {
        ncxi[a] = cxi[b];
        ncact[a] = cact[b];
        ++a; ++b;
      } else {
        ++a;
      }
    }
    cp.swap(np); cw.swap(nw); cxi.swap(ncxi); cact.swap(ncact);
    cF.assign(cp.size(), {}); cT.assign(cp.size(), {}); cpt.assign(cp.size(), {});
    build_csr(n, cp, nullptr, coff, cidx);
    xref = x;
    find_lone();
    woff_ref = woff;
  }

  // --- the step, in the order of the physics ----------------------------------------------------
  // The first half-kick and the drift; its result is the largest squared displacement since the
  // neighbour lists were built, of the particles that are not lone.
  auto drift_loop(double dt) {
    const double hdt = 0.5 * dt;
    const long n = static_cast<long>(x.size());
    return range_loop(n, 0.0, [](double a, double b) { return std::max(a, b); }, [this, hdt, dt](long i0, long i1) {
      double m = 0;
      for (long i = i0; i < i1; ++i) {
        if (!fixt[i]) v[i] += (minv[i] * hdt) * f[i];
        if (!fixr[i]) w[i] += (iinv[i] * hdt) * t[i];
        x[i] += dt * v[i];
        if (is_lone[i]) continue;  // the gate checks the few lone particles one by one
        const Vec3 d = x[i] - xref[i];
        const double d2 = dot(d, d);
        // a NaN must not be lost to the maximum: it brings the rebuild, which stops the run
        if (!(d2 <= m)) m = std::isnan(d2) ? std::numeric_limits<double>::infinity() : d2;
      }
      return m;
    });
  }

  double move_walls(double dt) {
    double maxw = 0;
    for (std::size_t k = 0; k < walls.size(); ++k) {
      if (time >= walls[k].start_time) woff[k] += dt * walls[k].velocity;
      maxw = std::max(maxw, norm(woff[k] - woff_ref[k]));
    }
    return maxw;
  }

  // Hertz-Mindlin between particles that have no bond (the Verlet list).
  auto particle_contact_loop(double dt) {
    const long np = static_cast<long>(pi.size());
    const std::size_t nm = mats.size();
    const double rs = 1.0 / opt.speed_scale;
    return range_loop(np, std::size_t{0}, std::plus<>(), [this, nm, rs, dt](long p0, long p1) {
      std::size_t count = 0;
      for (long p = p0; p < p1; ++p) {
        const int i = pi[p], j = pj[p];
        const Vec3 d = x[j] - x[i];
        const double r = rad[i] + rad[j];
        const double d2 = dot(d, d);
        Slot& si = prow[ppos[2 * p]];
        Slot& sj = prow[ppos[2 * p + 1]];
        if (d2 >= r * r) {
          if (pact[p]) {
            pact[p] = 0;
            pxi[p] = {};
            si = {};
            sj = {};
          }
          continue;
        }
        ++count;
        pact[p] = 1;
        const double dist = std::sqrt(d2);
        const Vec3 n = d * (1.0 / dist);
        Vec3 F, Ti, Tj;
        sphere_contact(hc[mat[i] * nm + mat[j]], n, r - dist, rad[i], rad[j], rad[i] * rad[j] / r,
                       mphys[i] * mphys[j] / (mphys[i] + mphys[j]), v[i], w[i], v[j], w[j], dt, rs, pxi[p], F, Ti, Tj);
        si = {-F, Ti};
        sj = {F, Tj};
      }
      return count;
    });
  }

  // The bonded pairs' pass for this step: the bond law's constants and the state it updates.
  template <bool Extended>
  BondPass bond_pass(double dt) {
    BondPass k;
    k.g = &bg;
    k.s = &bs;
    k.hist = &bxi;
    k.brk = broken.data();
    k.row = brow.data();
    k.reach = bg.rsum.data();
    k.X = x.data();
    k.V = v.data();
    k.W = w.data();
    k.hc = hc.data();
    k.c = bc;
    k.inc = laws::bond_increment_coeffs(bc, dt);
    k.inv_area = 1.0 / bc.area;
    k.area2 = bc.area * bc.area;
    k.r_over_j = bc.radius / bc.polar;
    const double kbend = 2 * bc.radius / bc.polar;
    k.kbend2 = kbend * kbend;
    k.dt = dt;
    k.rs = 1.0 / opt.speed_scale;
    if constexpr (Extended) {
      k.weibull = bp.strength_weibull_modulus > 0;
      k.soften = bp.softening_ratio > 0;
      k.rated = bp.rate_sensitivity > 0;
      k.wsoft = bp.softening_ratio;
      k.beta = bp.rate_sensitivity;
      k.rate_ref = bp.reference_rate;
      k.inv_speed = 1.0 / opt.speed_scale;
      // the filter's time constant in simulated time is rate_filter_time / speed_scale
      k.rate_a = bp.rate_filter_time > 0 ? std::min(1.0, dt * opt.speed_scale / bp.rate_filter_time) : 1.0;
      k.wfac = k.weibull ? bstr.data() : nullptr;
      k.rmax = k.soften ? brmax.data() : nullptr;
      k.rate = k.rated ? brate.data() : nullptr;
    }
    return k;
  }

  // packs of consecutive bonds, the threads sharing chunks of kBondChunk
  template <bool Extended>
  auto bond_loop(const BondPass& k) const {
    const long nb = static_cast<long>(bi.size());
    const long nchunks = (nb + kBondChunk - 1) / kBondChunk;
    const BondRange range = bonds_kernel<Extended>();
    return range_loop(nchunks, BondCounts{}, std::plus<>(), [&k, range, nb](long c0, long c1) {
      BondCounts c;
      range(k, c0 * kBondChunk, std::min(nb, c1 * kBondChunk), c);
      return c;
    });
  }

  // the bonds that broke in this step's pass, in bond order
  void record_breaks(const BondCounts& counts) {
    const long nb = static_cast<long>(bi.size());
    if (counts.newly) {
      for (long b = 0; b < nb; ++b) {
        if (broken[b] == kNewTensile || broken[b] == kNewShear) {
          BondBreak r;
          r.time = time;
          r.bond = static_cast<int>(b);
          r.position = 0.5 * (x[bi[b]] + x[bj[b]]);
          r.mode = broken[b] == kNewTensile ? BreakMode::tensile : BreakMode::shear;
          breaks.push_back(r);
          broken[b] = kBroken;
          ++nbroken;
        }
      }
    }
  }

  auto wall_contact_loop(double dt) {
    const long nc = static_cast<long>(cp.size());
    const std::size_t nm = mats.size();
    const double rs = 1.0 / opt.speed_scale;
    return range_loop(nc, 0, [](int, int) { return 0; }, [this, nm, rs, dt](long c0, long c1) {
      for (long c = c0; c < c1; ++c) {
        const int p = cp[c], k = cw[c];
        const WallSpec& wl = walls[k];
        const laws::WallHit h = laws::wall_hit(wl, x[p] - woff[k], rad[p]);
        if (h.overlap <= 0) {
          if (cact[c]) {
            cact[c] = 0;
            cxi[c] = {};
            cF[c] = {}; cT[c] = {};
          }
          continue;
        }
        cact[c] = 1;
        const double rc = rad[p] - h.overlap;
        const Vec3 vw = time >= wl.start_time ? wl.velocity : Vec3{};
        const Vec3 vrel = v[p] + cross(w[p], -rc * h.n) - vw;
        const laws::HertzCoeffs& co = hc[mat[p] * nm + wl.material];
        const laws::HertzResult r = laws::hertz_mindlin(co, h.n, h.overlap, rad[p], mphys[p], vrel, dt, rs, cxi[c]);
        Vec3 tq = -rc * cross(h.n, r.ft);
        tq -= rc * laws::rolling_torque_unit(co.mu_r, r.fn_elastic, -w[p]);
        cF[c] = r.fn * h.n + r.ft;
        cT[c] = tq;
        cpt[c] = x[p] - rc * h.n;
      }
      return 0;
    });
  }

  // Every interaction of the step, into its slots: Hertz-Mindlin between unbonded particles (the
  // pair slots), the bonded pairs (parallel bond, breakage and contact: the bond slots) and the
  // walls (the wall-contact slots). The three loops write disjoint slots (and per-bond or
  // per-contact state: a broken pair's reach, the histories) and read only the positions and
  // velocities, so one team runs them without a barrier between them. Returns the
  // particle-particle contacts (unbonded, and bonded pairs whose spheres touch).
  //
  // Bonded pairs: the brittle bond runs in SIMD packs of consecutive bonds; the extended kernel
  // (strength factors, softening, rate-dependent strength) is a separate instantiation, one bond at
  // a time. Both run the same per-bond operations (BondPass::pair), so with neutral extensions they
  // agree bit for bit.
  // The step's loops after the drift, with the loops and gates `before` (if any) in front of them,
  // in one team: contacts, bonds (and their breakage) and walls into their slots; once all are
  // written, each particle's gather, damping and second half-kick. Returns the particle-particle
  // contacts, or nothing if a gate in `before` did not pass (then nothing after it ran).
  template <class... Before>
  std::optional<std::size_t> interactions_and_kick(double dt, Before&... before) {
    return bext ? interactions_and_kick_as<true>(dt, before...) : interactions_and_kick_as<false>(dt, before...);
  }
  template <bool Extended, class... Before>
  std::optional<std::size_t> interactions_and_kick_as(double dt, Before&... before) {
    const BondPass k = bond_pass<Extended>(dt);
    Meeting all_slots_written;
    // the phases: the drift (when it is in `before`) 0, the interactions 1, the gather and kick 2
    constexpr int first_phase = 1 - (0 + ... + (is_meeting<Before> || is_gate<Before> ? 1 : 0));
    const auto results = run_together(shares, first_phase, threads_for(pi.size() + bi.size() + cp.size()), before..., particle_contact_loop(dt),
                                      bond_loop<Extended>(k), wall_contact_loop(dt), all_slots_written, gather_and_kick_loop(dt));
    if (!(gate_open(before) && ...)) return std::nullopt;
    constexpr std::size_t first = sizeof...(Before);
    const std::size_t touching = std::get<first>(results);
    const BondCounts& bonded = std::get<first + 1>(results);
    record_breaks(bonded);
    return touching + bonded.touching;
  }

  // Sum the slot forces onto each particle in fixed order (clearing the previous step's forces),
  // apply local damping, then the second half-kick (none with dt = 0: the forces of the initial state).
  auto gather_and_kick_loop(double dt) {
    const double hdt = 0.5 * dt;
    const long n = static_cast<long>(x.size());
    return range_loop(n, 0, [](int, int) { return 0; }, [this, hdt, dt](long i0, long i1) {
      const double alpha = opt.local_damping;
      const Vec3 g = opt.gravity;
      for (long i = i0; i < i1; ++i) {
        Wrench ft = Wrench::of(fext[i] + mphys[i] * g, {});
        for (int k = boff[i]; k < boff[i + 1]; ++k) ft += Wrench::of(brow[k]);
        for (int k = poff[i]; k < poff[i + 1]; ++k) ft += Wrench::of(prow[k]);
        for (int k = coff[i]; k < coff[i + 1]; ++k) {
          const int c = cidx[k] >> 1;
          ft += Wrench::of(cF[c], cT[c]);
        }
        if (alpha > 0) ft.damp(Wrench::of(v[i], w[i]), alpha);
        const Vec3 F = ft.force(), T = ft.torque();
        f[i] = F;
        t[i] = T;
        if (dt > 0) {
          if (!fixt[i]) v[i] += (minv[i] * hdt) * F;
          if (!fixr[i]) w[i] += (iinv[i] * hdt) * T;
        }
      }
      return 0;
    });
  }

  void sensors(double dt) {
    for (std::size_t k = 0; k < walls.size(); ++k) {
      wstate[k].force = {};
      wstate[k].torque = {};
      wstate[k].displacement = woff[k];
    }
    for (std::size_t c = 0; c < cp.size(); ++c) {
      if (!cact[c]) continue;
      WallState& s = wstate[cw[c]];
      const WallSpec& wl = walls[cw[c]];
      s.force -= cF[c];
      const Vec3 ref = (wl.kind == WallKind::box ? wl.center : wl.point) + woff[cw[c]];
      s.torque += cross(cpt[c] - ref, -cF[c]);
    }
    if (dt <= 0) return;
    double p = 0;
    for (std::size_t k = 0; k < walls.size(); ++k)
      if (time >= walls[k].start_time) p -= dot(wstate[k].force, walls[k].velocity);
    for (int i : fixed_list) p += dot(f[i], v[i]);
    work += p * dt;
  }

  void compute_forces() {
    ncontacts = *interactions_and_kick(0.0);
    sensors(0.0);
  }

  void step() {
    if (!prepared) prepare();
    if (bonds_pending && time >= bond_time) form_bonds();
    const double dt = ts.dt;
    const double wall_moved = move_walls(dt);  // prescribed wall motion
    // half-kick and drift; then, while the Verlet skin holds, the contacts, bonds (and their
    // breakage) and walls, and each particle's gather, damping and second half-kick: one team
    auto drift = drift_loop(dt);
    Gate skin_holds{[&] { return lists_hold(std::sqrt(drift.result()), wall_moved); }};
    if (const auto touching = interactions_and_kick(dt, drift, skin_holds)) {
      ncontacts = *touching;
    } else {
      build_neighbours();  // the Verlet skin was exceeded: new lists, then the rest of the step
      ncontacts = *interactions_and_kick(dt);
    }
    time += dt;
    ++nstep;
    sensors(dt);            // wall forces and torques, work input
    shares.end_step();      // the threads' stretches follow their measured speeds
    if (opt.blowup_check_every > 0 && nstep % opt.blowup_check_every == 0) check_blowup();
    if (has_fext || dot(opt.gravity, opt.gravity) > 0) {
      double p = 0;
      for (std::size_t i = 0; i < x.size(); ++i) p += dot(fext[i], v[i]);
      work += p * dt;
    }
  }

  double potential() const {
    double pe = 0;
    if (dot(opt.gravity, opt.gravity) > 0)
      for (std::size_t i = 0; i < x.size(); ++i) pe -= mphys[i] * dot(opt.gravity, x[i]);
    return pe;
  }

  // The kinetic energy alone (one pass over the particles; the whole energy() took 1.3 % of a
  // 2-thread straw step at one check in 100 steps, while the other thread waited): it is part of
  // the total, so it never stops a run the total would not, and a blow-up grows it as fast.
  void check_blowup() {
    double now = 0;
    for (std::size_t i = 0; i < x.size(); ++i) now += 0.5 * m[i] * dot(v[i], v[i]) + 0.5 * inertia[i] * dot(w[i], w[i]);
    std::string why;
    if (!std::isfinite(now)) {
      why = "non-finite velocities (NaN)";
    } else {
      const double budget = std::abs(e0) + std::abs(work) + std::abs(potential() - pe0);
      if (now > 100.0 * budget + 1e-9) why = fmt::format("kinetic energy grew to {:.4g} J from a budget of {:.4g} J", now, budget);
    }
    if (!why.empty()) blow_up(why);
  }
  [[noreturn]] void blow_up(const std::string& why) const {
    throw BlowUpError(fmt::format(
        "simulation blew up at t = {:.6g} s (step {}): {}; time step dt = {:.6g} s, limited by mode {} "
        "(stable limit {:.6g} s) -- lower the time step or its safety factor",
        time, nstep, why, ts.dt, ts.mode, ts.stable_limit));
  }

  Energy energy() const {
    Energy e;
    for (std::size_t i = 0; i < x.size(); ++i) {
      e.kinetic_translational += 0.5 * m[i] * dot(v[i], v[i]);
      e.kinetic_rotational += 0.5 * inertia[i] * dot(w[i], w[i]);
    }
    for (std::size_t b = 0; b < bi.size(); ++b)
      if (!broken[b]) {
        // a softening bond stores (1 - D) of its undamaged energy: the energy of the transmitted
        // forces on the secant it unloads along (the rest is dissipated in fracture)
        if (bext) e.bond_elastic += bond_transmitted_fraction(b) * laws::bond_energy(bc, bs[b]);
        else e.bond_elastic += laws::bond_energy(bc, bs[b]);
      }
    const std::size_t nm = mats.size();
    for (std::size_t p = 0; p < pi.size(); ++p) {
      const int i = pi[p], j = pj[p];
      const double r = rad[i] + rad[j];
      const double overlap = r - norm(x[j] - x[i]);
      if (overlap <= 0) continue;
      const laws::HertzCoeffs& c = hc[mat[i] * nm + mat[j]];
      const double a = std::sqrt(rad[i] * rad[j] / r * overlap);
      e.contact_elastic += 0.4 * (4.0 / 3.0) * c.e_star * a * overlap * overlap + 0.5 * 8 * c.g_star * a * dot(pxi[p], pxi[p]);
    }
    for (std::size_t b = 0; b < bi.size(); ++b) {  // bonded pairs in contact
      const double overlap = bg.rsum[b] - norm(x[bg.j[b]] - x[bg.i[b]]);
      if (overlap <= 0) continue;
      const laws::HertzCoeffs& c = hc[bg.hci[b]];
      const double a = std::sqrt(bg.rstar[b] * overlap);
      const Vec3 xi = bxi[b];
      e.contact_elastic += 0.4 * (4.0 / 3.0) * c.e_star * a * overlap * overlap + 0.5 * 8 * c.g_star * a * dot(xi, xi);
    }
    for (std::size_t c = 0; c < cp.size(); ++c) {
      const laws::WallHit h = laws::wall_hit(walls[cw[c]], x[cp[c]] - woff[cw[c]], rad[cp[c]]);
      if (h.overlap <= 0) continue;
      const laws::HertzCoeffs& co = hc[mat[cp[c]] * nm + walls[cw[c]].material];
      const double a = std::sqrt(rad[cp[c]] * h.overlap);
      e.contact_elastic += 0.4 * (4.0 / 3.0) * co.e_star * a * h.overlap * h.overlap + 0.5 * 8 * co.g_star * a * dot(cxi[c], cxi[c]);
    }
    return e;
  }
};

Simulation::Simulation(SimulationOptions options) : p_(std::make_unique<Impl>()) {
  options.validate();
  p_->opt = options;
}
Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

int Simulation::add_material(const Material& mm) {
  mm.validate();
  Impl& s = *p_;
  const std::size_t old = s.mats.size();
  std::vector<PairProperties> np((old + 1) * (old + 1));
  for (std::size_t a = 0; a < old; ++a)
    for (std::size_t b = 0; b < old; ++b) np[a * (old + 1) + b] = s.pair_props[a * old + b];
  s.pair_props.swap(np);
  s.mats.push_back(mm);
  return static_cast<int>(old);
}
void Simulation::set_pair(int a, int b, const PairProperties& pp) {
  pp.validate();
  Impl& s = *p_;
  const int nm = static_cast<int>(s.mats.size());
  if (a < 0 || b < 0 || a >= nm || b >= nm) throw InputError("set_pair: unknown material");
  s.pair_props[a * nm + b] = pp;
  s.pair_props[b * nm + a] = pp;
}
int Simulation::add_particle(Vec3 xx, double radius, double contact_radius, int material, Vec3 vv, Vec3 ww) {
  Impl& s = *p_;
  if (s.prepared) throw InputError("particles must be added before the first step");
  if (!(radius > 0)) throw InputError(fmt::format("particle radius must be > 0 (got {} m)", radius));
  if (!(contact_radius >= radius))
    throw InputError(fmt::format("contact radius {} m must be >= the radius {} m", contact_radius, radius));
  if (material < 0 || static_cast<std::size_t>(material) >= s.mats.size())
    throw InputError(fmt::format("particle material index {} is not defined", material));
  s.x.push_back(xx); s.v.push_back(vv); s.w.push_back(ww);
  s.fext.push_back({});
  s.rad.push_back(radius); s.crad.push_back(contact_radius); s.mat.push_back(material);
  s.fixt.push_back(0); s.fixr.push_back(0);
  return static_cast<int>(s.x.size() - 1);
}
void Simulation::fix(int i, bool translation, bool rotation) {
  p_->check_particle(i);
  p_->fixt[i] = translation;
  p_->fixr[i] = rotation;
  if (p_->prepared) {
    p_->fixed_list.clear();
    for (std::size_t k = 0; k < p_->x.size(); ++k)
      if (p_->fixt[k]) p_->fixed_list.push_back(static_cast<int>(k));
  }
}
void Simulation::set_velocity(int i, Vec3 vv) { p_->check_particle(i); p_->v[i] = vv; }
void Simulation::set_angular_velocity(int i, Vec3 ww) { p_->check_particle(i); p_->w[i] = ww; }
void Simulation::set_external_force(int i, Vec3 ff) {
  p_->check_particle(i);
  p_->fext[i] = ff;
  if (dot(ff, ff) > 0) p_->has_fext = true;
}
int Simulation::add_wall(const WallSpec& wl) {
  Impl& s = *p_;
  if (s.prepared) throw InputError("walls must be added before the first step");
  WallSpec c = wl;
  if (c.kind == WallKind::plane) {
    const double nn = norm(c.normal);
    if (!(nn > 0)) throw InputError(fmt::format("wall '{}': plane normal must be non-zero", c.name));
    c.normal = c.normal * (1.0 / nn);
  } else if (c.kind == WallKind::box) {
    if (!(c.half_extents.x > 0 && c.half_extents.y > 0 && c.half_extents.z > 0))
      throw InputError(fmt::format("wall '{}': box extents must be > 0", c.name));
  } else if (c.triangles.empty()) {
    throw InputError(fmt::format("wall '{}': mesh has no triangles", c.name));
  }
  s.walls.push_back(c);
  s.wstate.push_back({});
  s.woff.push_back({});
  s.woff_ref.push_back({});
  return static_cast<int>(s.walls.size() - 1);
}
void Simulation::set_bonds(const BondParameters& b, double formation_time) {
  b.validate();
  p_->bp = b;
  p_->have_bonds = true;
  p_->bonds_pending = true;
  p_->bond_time = formation_time;
  if (p_->prepared) {
    p_->bc = laws::bond_coeffs(b);
    p_->setup_bond_extensions();
  }
}
int Simulation::add_bond(int i, int j) {
  Impl& s = *p_;
  s.check_particle(i);
  s.check_particle(j);
  if (i == j) throw InputError("a bond needs two different particles");
  if (s.prepared) throw InputError("explicit bonds must be added before the first step");
  if (!s.have_bonds) throw InputError("set_bonds() before add_bond()");
  s.bi.push_back(std::min(i, j));
  s.bj.push_back(std::max(i, j));
  s.bs.resize(s.bi.size());
  s.broken.push_back(kIntact);
  return static_cast<int>(s.bi.size() - 1);
}
void Simulation::set_local_damping(double alpha) {
  SimulationOptions o = p_->opt;
  o.local_damping = alpha;
  o.validate();
  p_->opt = o;
}
const TimeStepInfo& Simulation::time_step() {
  if (!p_->prepared) p_->prepare();
  return p_->ts;
}
void Simulation::step() { p_->step(); }
void Simulation::run(long n) {
  for (long k = 0; k < n; ++k) p_->step();
}
double Simulation::time() const { return p_->time; }
long Simulation::steps() const { return p_->nstep; }
std::size_t Simulation::particle_count() const { return p_->x.size(); }
Vec3 Simulation::position(int i) const { return p_->x.at(i); }
Vec3 Simulation::velocity(int i) const { return p_->v.at(i); }
Vec3 Simulation::angular_velocity(int i) const { return p_->w.at(i); }
Vec3 Simulation::force(int i) const {
  p_->check_particle(i);
  return p_->prepared ? p_->f[i] : Vec3{};  // none before the first step (or time_step())
}
double Simulation::radius(int i) const { return p_->rad.at(i); }
double Simulation::mass(int i) const {
  const Impl& s = *p_;
  const double r = s.rad.at(i);
  return s.mats[s.mat[i]].density * s.opt.mass_scale * 4.0 / 3.0 * std::numbers::pi * r * r * r;
}
std::size_t Simulation::bond_count() const { return p_->bi.size(); }
bool Simulation::is_fixed(int i) const { return p_->fixt.at(i) != 0; }
std::size_t Simulation::broken_bond_count() const { return p_->nbroken; }
std::pair<int, int> Simulation::bond_ends(int b) const { return {p_->bi.at(b), p_->bj.at(b)}; }
bool Simulation::bond_broken(int b) const { return p_->broken.at(b) != kIntact; }
double Simulation::bond_normal_force(int b) const {
  const double fn = p_->bs.fn.at(b);
  return p_->bext ? p_->bond_transmitted_fraction(b) * fn : fn;
}
Vec3 Simulation::bond_shear_force(int b) const {
  p_->bs.fn.at(b);  // range check
  const Vec3 ft = p_->bs[b].ft;
  return p_->bext ? p_->bond_transmitted_fraction(b) * ft : ft;
}
double Simulation::bond_utilisation(int b) const {
  const Impl& s = *p_;
  s.bs.fn.at(b);
  const double strength =
      bond_strength_factor(b) * laws::rate_strength_gain(bond_deformation_rate(b), s.bp.reference_rate, s.bp.rate_sensitivity);
  const laws::BondCoeffs c = laws::bond_coeffs(s.bp);
  return laws::bond_stress_ratio(c, s.bs[b], c.sigma_c * strength, c.tau_c * strength).r;
}
double Simulation::bond_damage(int b) const {
  p_->bs.fn.at(b);
  return 1.0 - p_->bond_transmitted_fraction(b);
}
double Simulation::bond_strength_factor(int b) const {
  p_->bs.fn.at(b);
  const Impl& s = *p_;
  return s.bp.strength_weibull_modulus > 0 && static_cast<std::size_t>(b) < s.bstr.size() ? s.bstr[b] : 1.0;
}
double Simulation::bond_deformation_rate(int b) const {
  p_->bs.fn.at(b);
  const Impl& s = *p_;
  return s.bp.rate_sensitivity > 0 && static_cast<std::size_t>(b) < s.brate.size() ? s.brate[b] : 0.0;
}
const std::vector<BondBreak>& Simulation::breaks() const { return p_->breaks; }
std::size_t Simulation::contact_count() const { return p_->ncontacts; }
long Simulation::neighbour_rebuilds() const { return p_->rebuilds; }
const WallState& Simulation::wall_state(int w) const { return p_->wstate.at(w); }
std::size_t Simulation::wall_count() const { return p_->walls.size(); }
const WallSpec& Simulation::wall_spec(int w) const { return p_->walls.at(w); }
Energy Simulation::energy() const {
  if (!p_->prepared) return {};
  return p_->energy();
}
Vec3 Simulation::linear_momentum() const {
  Vec3 s;
  for (std::size_t i = 0; i < p_->x.size(); ++i) s += mass(static_cast<int>(i)) * p_->v[i];
  return s;
}
Vec3 Simulation::angular_momentum() const {
  Vec3 s;
  for (std::size_t i = 0; i < p_->x.size(); ++i) {
    const double mi = mass(static_cast<int>(i));
    s += mi * cross(p_->x[i], p_->v[i]) + (0.4 * mi * p_->rad[i] * p_->rad[i]) * p_->w[i];
  }
  return s;
}
double Simulation::work_input() const { return p_->work; }

}  // namespace dem

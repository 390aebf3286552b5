#include <dem/curve.hpp>

#include <fmt/format.h>

#include <algorithm>

namespace dem {

void Curve::add(double t, double d, double f, const std::vector<double>& extras) {
  time_s.push_back(t);
  displacement_mm.push_back(d);
  force_N.push_back(f);
  if (extra.size() < extras.size()) extra.resize(extras.size());
  for (std::size_t k = 0; k < extras.size(); ++k) extra[k].push_back(extras[k]);
}

std::size_t Curve::peak_index() const {
  if (force_N.empty()) return 0;
  return static_cast<std::size_t>(std::max_element(force_N.begin(), force_N.end()) - force_N.begin());
}
double Curve::peak_force_N() const { return force_N.empty() ? 0.0 : force_N[peak_index()]; }
double Curve::displacement_at_peak_mm() const { return force_N.empty() ? 0.0 : displacement_mm[peak_index()]; }

double Curve::initial_slope_N_per_mm(double fraction) const {
  const std::size_t n = size();
  if (n < 2) return 0.0;
  const double target = fraction * peak_force_N();
  std::size_t end = 1;
  while (end < n - 1 && force_N[end] < target) ++end;
  const std::size_t m = end + 1;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < m; ++k) {
    sx += displacement_mm[k];
    sy += force_N[k];
    sxx += displacement_mm[k] * displacement_mm[k];
    sxy += displacement_mm[k] * force_N[k];
  }
  const double den = m * sxx - sx * sx;
  return den > 0 ? (m * sxy - sx * sy) / den : 0.0;
}

double Curve::energy_to_peak_J() const {
  const std::size_t p = peak_index();
  double e = 0;
  for (std::size_t k = 1; k <= p && k < size(); ++k)
    e += 0.5 * (force_N[k] + force_N[k - 1]) * (displacement_mm[k] - displacement_mm[k - 1]);
  return e * 1e-3;  // N mm -> J
}

std::string Curve::to_csv() const {
  std::string s = "time_s,displacement_mm,force_N";
  for (const auto& nm : extra_names) s += "," + nm;
  s += "\n";
  for (std::size_t k = 0; k < size(); ++k) {
    // + 0.0: a negative zero (a wall just out of contact) is written 0, not -0
    s += fmt::format("{:.9g},{:.9g},{:.9g}", time_s[k] + 0.0, displacement_mm[k] + 0.0, force_N[k] + 0.0);
    for (const auto& col : extra) s += fmt::format(",{:.9g}", (k < col.size() ? col[k] : 0.0) + 0.0);
    s += "\n";
  }
  return s;
}

ContactAfterPeak contact_after_peak(const Curve& c) {
  ContactAfterPeak out;
  if (c.force_N.empty()) return out;
  const std::size_t peak = c.peak_index();
  const double floor = 1e-9 * c.force_N[peak];
  if (!(c.force_N[peak] > 0)) return out;
  double after = 0, without = 0;
  bool lost = false;
  for (std::size_t k = peak + 1; k < c.size(); ++k) {
    const double dx = c.displacement_mm[k] - c.displacement_mm[k - 1];
    const bool none = !(c.force_N[k] > floor);
    after += dx;
    if (none) without += dx;
    out.regained += lost && !none;
    lost = none;
  }
  out.share_at_zero = after > 0 ? without / after : 0.0;
  return out;
}

}  // namespace dem

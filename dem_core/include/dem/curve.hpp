#pragma once
// A force-displacement curve and the responses computed from it. The calibration pipeline and the
// diagnosis use these same definitions.
#include <string>
#include <vector>

namespace dem {

struct Curve {
  std::vector<double> time_s;           // nominal test time (simulated time x speed scale)
  std::vector<double> displacement_mm;  // travel of the measuring wall along its motion
  std::vector<double> force_N;          // reaction on the wall against its motion (>= 0 when resisted)
  // further named columns (e.g. force_x_N), each the same length as time_s
  std::vector<std::string> extra_names;
  std::vector<std::vector<double>> extra;

  std::size_t size() const { return time_s.size(); }
  void add(double t, double d_mm, double f_n, const std::vector<double>& extras = {});

  std::size_t peak_index() const;               // first index of the maximum force
  double peak_force_N() const;                  // max force
  double displacement_at_peak_mm() const;       // displacement at the first maximum
  // Least-squares slope (N/mm) of force on displacement over the points from the start up to the
  // first one whose force reaches `fraction` of the peak (at least two points).
  double initial_slope_N_per_mm(double fraction = 0.5) const;
  double energy_to_peak_J() const;              // trapezoidal integral of F dx from the start to the peak
  // CSV with a header: time_s,displacement_mm,force_N[,extras]
  std::string to_csv() const;
};

// How the measuring wall kept its contact with the specimen after the peak: how often the force
// came back from 0 N, and the share of the post-peak travel at 0 N (no force above 1e-9 of the
// peak). A blade that has cut through loses contact once; a specimen broken into fragments is lost
// and met again and again.
struct ContactAfterPeak {
  int regained = 0;
  double share_at_zero = 0;
  // Broken apart: contact regained at least 5 times, at 0 N over at least a tenth of the travel
  // (helper-51's shattered soybean seed: 24 to 73 times, 32 to 56 %; a cut straw: once, 26 %;
  // rice straw's shear: twice, 3 %).
  bool broke_apart() const { return regained >= 5 && share_at_zero >= 0.1; }
};

// Example: `if (dem::contact_after_peak(curve).broke_apart()) warn(...)`.
ContactAfterPeak contact_after_peak(const Curve& curve);

}  // namespace dem

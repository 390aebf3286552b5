// diagnose/align.hpp — putting a recording and a simulated curve on one footing: contact onset,
// baseline offset, the noise of the recording (from the pre-contact baseline, or the
// high-frequency residual when the baseline is too short), the phases of the test, and the windows
// where the residual (recording - simulation) is significant.
//
// Example:
//   auto a = diagnose::align_recording(rec);               // onset, baseline, noise
//   auto sim = diagnose::interpolate(curve.displacement_mm, curve.force_N, a.x_mm);
//   auto w = diagnose::residual_windows(a.x_mm, residual, a.noise, diagnose::phases_of(a.x_mm, a.force_N));
#pragma once

#include "diagnose/recording.hpp"

#include <string>
#include <vector>

namespace diagnose {

struct AlignOptions {
    double onset_sigmas = 5.0;          ///< contact: force above the baseline by this many noise SDs ...
    double onset_peak_fraction = 0.02;  ///< ... and by this fraction of the peak
    int min_baseline_samples = 30;      ///< fewer pre-contact samples: noise from second differences (an SD from
                                        ///< n samples is uncertain by ~1/sqrt(2n): 13 % at 30, 22 % at 10)
    double contact_sigmas = 10.0;       ///< a recording whose peak is not this many SDs above the baseline never reached contact
    double family_alpha = 0.001;        ///< false-alarm probability of the window search (Bonferroni over runs)
    double min_z = 4.0;                 ///< and at least this z (whatever the count of runs)
    int min_window_samples = 5;
    /// The pre-contact samples kept before the onset, over this multiple of the travel from the onset
    /// to the peak (0: from the onset on). The fits compare them with the model too: where the
    /// recording reads no force, a model that already carries some is wrong. Without them a toe
    /// could stretch into the travel before the detected onset for free (a long toe of low force
    /// fits as well as the true, shorter one; docs/DIAGNOSE.md, Fitting).
    double pre_contact_span = 1.0;
    void validate() const;
};

struct Noise {
    double sigma_N = 0;   ///< SD of the measurement noise
    double rho1 = 0;      ///< lag-1 autocorrelation (filtering in the machine), 0 when unknown
    std::size_t samples = 0;
    std::string source;   ///< "pre-contact baseline (N samples)" or "second differences ..."
    bool from_baseline = false;  ///< from the pre-contact baseline (else from second differences)
    /// Effective samples per sample for an AR(1) noise: (1 - rho) / (1 + rho), in [0.05, 1].
    double efficiency() const;
};

struct AlignedRecording {
    std::string source;
    std::vector<double> x_mm;      ///< displacement from the contact onset (negative before it: AlignOptions::pre_contact_span)
    std::vector<double> force_N;   ///< baseline removed
    std::vector<double> time_s;    ///< from the onset (empty without time)
    double onset_mm = 0;           ///< in the recording's own displacement
    double baseline_N = 0;
    std::size_t baseline_samples = 0;  ///< how many samples the baseline's median was taken over
    /// Of those, the ones before the pre-contact samples kept in x_mm (all of them where
    /// AlignOptions::pre_contact_span is 0), and their median less baseline_N: what the baseline
    /// tells a fit beyond the samples it compares itself (which hold the others already).
    std::size_t baseline_samples_not_kept = 0;
    double baseline_not_kept_N = 0;
    std::size_t pre_contact_samples = 0;  ///< samples of the recording before the onset
    std::size_t contact_index = 0;        ///< the first of x_mm at the onset (those before it are pre-contact samples kept)
    double speed_mm_min = 0;
    double sampling_hz = 0;
    double peak_N = 0, x_peak_mm = 0;
    Noise noise;
    std::vector<std::string> notes;
};

/// Throws RecordingError when the recording never reaches contact.
AlignedRecording align_recording(const Recording& r, const AlignOptions& o = {});

/// Robust SD of white noise from second differences: d2 = e[i+1] - 2e[i] + e[i-1] has variance
/// 6 s^2, and the MAD of d2 over sqrt(6) estimates s. 0 with fewer than 5 differences. Of a
/// recording's own samples it is biased high at a coarse sampling, where the curve's bends (toe,
/// peak, drop) are a large share of the differences; of its residual against a smooth simulation
/// of the same test, whose bends take out the recording's, much less (docs/DIAGNOSE.md, Noise).
///   double s = diagnose::second_difference_sigma(residual_N);
double second_difference_sigma(const std::vector<double>& f);

/// Linear interpolation of (x, y) at the points of `at` (x made non-decreasing; outside: end values).
std::vector<double> interpolate(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& at);

struct Phases {
    double toe_end_mm = 0;      ///< force first reaches 10 % of the peak
    double elastic_end_mm = 0;  ///< 70 % of the peak
    double peak_mm = 0;
    double drop_end_mm = 0;     ///< after the peak, first below 20 % of the peak (or the end)
    std::string at(double x_mm) const;  ///< seating/toe | elastic rise | approach to peak | post-peak drop | tail
};
Phases phases_of(const std::vector<double>& x_mm, const std::vector<double>& force_N);

struct Window {
    double from_mm = 0, to_mm = 0;
    std::string phase;
    double mean_residual_N = 0;  ///< recording - simulation
    double se_N = 0;             ///< standard error (noise SD / sqrt(effective samples))
    double z = 0;
    std::size_t samples = 0;
    std::string describe() const;  ///< "post-peak drop, 1.2–3.0 mm: the recording carries 6.1 ± 0.4 N more than the simulation"
};

/// Runs of one sign of the smoothed residual, split at phase boundaries, kept when |mean| / SE
/// exceeds max(min_z, the Bonferroni z for family_alpha over the runs tested). `model_variance_N2`
/// (per sample, optional): the model's specimen-to-specimen variance. It is correlated over a
/// window (one specimen's breaks shift a stretch of the curve), so a window's SE^2 is the noise's
/// sigma^2 / n_eff plus the window's mean model variance, which does not shrink with the samples.
std::vector<Window> residual_windows(const std::vector<double>& x_mm, const std::vector<double>& residual_N, const Noise& noise,
                                     const Phases& phases, const AlignOptions& o = {},
                                     const std::vector<double>* model_variance_N2 = nullptr);

/// The z a residual's mean (or slope) must exceed to be significant, one of `tests` at once:
/// max(min_z, the two-sided Bonferroni z for family_alpha over the tests).
///   double zc = diagnose::significance_z(2, {});  // 4.0: min_z, above the 3.48 of alpha 0.001 / 2
double significance_z(std::size_t tests, const AlignOptions& o = {});

/// A straight line through the residual over the test's tail (beyond the post-peak drop, Phases):
/// its slope and the slope's standard error for the recording's noise, sigma / sqrt(efficiency x
/// sum (x - mean x)^2) (least squares, AR(1) efficiency). None of the library's physics leaves the
/// tail of its residual sloping once it is modelled: friction is a constant there, and the bond laws
/// have done their work. A drifting load cell does, and the window search misses it, because a
/// broad trend under noise splits into short runs of either sign (docs/DIAGNOSE.md, Verdict rules).
/// `samples` is 0 where the tail has fewer than 2 x min_window_samples samples.
///   auto t = diagnose::tail_trend(x_mm, residual_N, noise, diagnose::phases_of(x_mm, force_N));
///   if (std::abs(t.z) > diagnose::significance_z(1)) std::puts(t.describe().c_str());
struct TailTrend {
    double slope_N_per_mm = 0, se_N_per_mm = 0, z = 0;
    double from_mm = 0, to_mm = 0;
    std::size_t samples = 0;
    std::string describe() const;  ///< "tail, 3.0–7.6 mm, by 0.42 ± 0.10 N/mm"
};
TailTrend tail_trend(const std::vector<double>& x_mm, const std::vector<double>& residual_N, const Noise& noise,
                     const Phases& phases, const AlignOptions& o = {});

}  // namespace diagnose

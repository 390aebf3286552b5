// Alignment, noise, phases and residual windows: see diagnose/align.hpp.
#include "diagnose/align.hpp"

#include <fmt/format.h>
#include <gsl/gsl_cdf.h>
#include <gsl/gsl_fit.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <string>

namespace diagnose {
namespace {

double median(std::vector<double> v) {
    if (v.empty()) return 0;
    const std::size_t m = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + m, v.end());
    double a = v[m];
    if (v.size() % 2 == 0) a = 0.5 * (a + *std::max_element(v.begin(), v.begin() + m));
    return a;
}

/// Upper-tail normal quantile by bisection on erfc.
double z_upper(double p) { return gsl_cdf_ugaussian_Qinv(p); }

}  // namespace

double second_difference_sigma(const std::vector<double>& f) {
    std::vector<double> d;
    for (std::size_t i = 1; i + 1 < f.size(); ++i) d.push_back(f[i + 1] - 2 * f[i] + f[i - 1]);
    if (d.size() < 5) return 0;
    const double med = median(d);
    for (auto& x : d) x = std::abs(x - med);
    return 1.4826 * median(d) / std::sqrt(6.0);
}

void AlignOptions::validate() const {
    auto bad = [](const char* k, double v, const char* why) {
        throw RecordingError(fmt::format("diagnose options: '{}' {} (got {})", k, why, v));
    };
    if (!(onset_sigmas > 0)) bad("onset_sigmas", onset_sigmas, "must be > 0");
    if (!(onset_peak_fraction > 0 && onset_peak_fraction < 0.5)) bad("onset_peak_fraction", onset_peak_fraction, "must be in (0, 0.5)");
    if (min_baseline_samples < 3) bad("min_baseline_samples", min_baseline_samples, "must be >= 3");
    if (!(family_alpha > 0 && family_alpha < 0.5)) bad("family_alpha", family_alpha, "must be in (0, 0.5)");
    if (!(min_z > 0)) bad("min_z", min_z, "must be > 0");
    if (min_window_samples < 2) bad("min_window_samples", min_window_samples, "must be >= 2");
    if (!(pre_contact_span >= 0)) bad("pre_contact_span", pre_contact_span, "must be >= 0");
}

double Noise::efficiency() const {
    const double r = std::clamp(rho1, 0.0, 0.99);
    return std::clamp((1 - r) / (1 + r), 0.05, 1.0);
}

AlignedRecording align_recording(const Recording& r, const AlignOptions& o) {
    o.validate();
    const auto& f = r.force_N;
    const auto& x = r.displacement_mm;
    const std::size_t n = f.size();
    AlignedRecording a;
    a.source = r.source;
    a.speed_mm_min = r.speed_mm_min ? *r.speed_mm_min : r.speed_from_data_mm_min;
    a.sampling_hz = r.sampling_hz;
    a.notes = r.notes;  // what reading it converted (kN to N, a sign reversed, ...) stays with it in diagnosis.json
    // The displacement must advance overall (the machine moves into the specimen).
    const double fmax = *std::max_element(f.begin(), f.end());
    if (!(x.back() > x.front())) {
        // receding travel with a force that mostly falls below its start: both counted negative
        const double start = median(std::vector<double>(f.begin(), f.begin() + std::min<std::size_t>(5, n)));
        const bool force_falls = start - *std::min_element(f.begin(), f.end()) > 2 * (fmax - start);
        throw RecordingError(fmt::format("{}: the displacement does not advance ({} mm at the start, {} mm at the end){}", r.source, x.front(), x.back(),
                                         !(x.back() < x.front()) ? ""
                                         : force_falls ? " — it recedes and the force falls: if the machine counts compression and the travel "
                                                         "into the specimen as negative, pass --negate force,displacement"
                                                       : " — it recedes: if the machine counts travel into the specimen as negative, "
                                                         "pass --negate displacement"));
    }
    // First guess of the pre-contact region: before the force first exceeds 10 % of its range.
    const double f0 = median(std::vector<double>(f.begin(), f.begin() + std::min<std::size_t>(5, n)));
    std::size_t i10 = 0;
    while (i10 < n && f[i10] < f0 + 0.1 * (fmax - f0)) ++i10;
    std::size_t ib = i10;
    while (ib > 0 && f[ib - 1] > f0 + 0.02 * (fmax - f0)) --ib;
    Noise noise;
    double baseline = f0;
    // A test that starts at its declared preload (a machine zeroes time and travel there, the force
    // tared before it) has no samples before contact: its first samples are the specimen already
    // loaded, and a baseline taken of them would be the preload's force (a blind null recording,
    // 0.5 N preload: baseline 1.14 N, and a compliance named; docs/DIAGNOSE.md, Reading the recordings).
    const std::optional<double>& preload = r.preload_N;
    // (its first sample at the preload, within half of it and 3 noise SDs: a tare offset far from
    // it, with a flat stretch before the rise, is a baseline like any other)
    const bool starts_loaded = preload && *preload > 0 && std::abs(f.front() - *preload) <= 0.5 * *preload + 3 * second_difference_sigma(f);
    if (starts_loaded) {
        ib = 0;
        baseline = 0;
        a.notes.push_back(fmt::format("the test starts at its declared preload ({:.4g} N; its first samples read {:.4g} N): no samples before "
                                      "contact; the force taken as tared before the preload (baseline 0 N), the contact at the first sample",
                                      *preload, f0));
    }
    if (ib >= static_cast<std::size_t>(o.min_baseline_samples)) {
        // Leave out the last fifth (it may already feel the contact); detrend linearly.
        const std::size_t nb = std::max<std::size_t>(o.min_baseline_samples, ib * 4 / 5);
        std::vector<double> seg(f.begin(), f.begin() + nb);
        baseline = median(seg);
        a.baseline_samples = nb;
        double sx = 0, sy = 0, sxx = 0, sxy = 0;
        for (std::size_t i = 0; i < nb; ++i) {
            sx += i;
            sy += seg[i];
            sxx += double(i) * i;
            sxy += i * seg[i];
        }
        const double slope = (nb * sxy - sx * sy) / (nb * sxx - sx * sx);
        const double icpt = (sy - slope * sx) / nb;
        std::vector<double> e(nb);
        for (std::size_t i = 0; i < nb; ++i) e[i] = seg[i] - icpt - slope * i;
        double ss = 0, c1 = 0;
        for (std::size_t i = 0; i < nb; ++i) ss += e[i] * e[i];
        for (std::size_t i = 1; i < nb; ++i) c1 += e[i] * e[i - 1];
        noise.sigma_N = std::sqrt(ss / std::max<double>(1, nb - 2));
        noise.rho1 = ss > 0 ? c1 / ss : 0;
        noise.samples = nb;
        noise.from_baseline = true;
        noise.source = fmt::format("pre-contact baseline ({} samples)", nb);
    } else {
        noise.sigma_N = second_difference_sigma(f);
        noise.rho1 = 0;
        noise.samples = n;
        noise.source = "second differences of the whole recording (pre-contact baseline too short)";
        a.baseline_samples = starts_loaded ? 0 : std::min<std::size_t>(5, n);
        if (ib >= 3) {
            // too few for a noise estimate, but the baseline is still best taken over them all
            const std::size_t nb = std::max<std::size_t>(3, ib * 4 / 5);
            baseline = median(std::vector<double>(f.begin(), f.begin() + nb));
            a.baseline_samples = nb;
        }
        if (!starts_loaded)
            a.notes.push_back(fmt::format("only {} samples before contact: baseline taken as the median of the first {} samples ({:.4g} N), "
                                          "noise from the high-frequency residual", ib, a.baseline_samples, baseline));
    }
    if (!(noise.sigma_N > 0)) {
        // A noiseless (synthetic) recording: a floor of 1e-6 of the peak keeps the statistics finite.
        noise.sigma_N = std::max(1e-9, 1e-6 * std::abs(fmax - baseline));
        a.notes.push_back("the recording has no measurable noise; a floor of 1e-6 of the peak is used");
    }
    const double rise = fmax - baseline;
    if (!(rise > o.contact_sigmas * noise.sigma_N) || i10 >= n) {
        // A force that falls far below the baseline is a test recorded with compression negative,
        // not a test without contact: say so, and how to read it, rather than guess the sign.
        const double fall = baseline - *std::min_element(f.begin(), f.end());
        if (fall > o.contact_sigmas * noise.sigma_N && fall > 2 * std::max(rise, 0.0))
            throw RecordingError(fmt::format("{}: the force falls {:.3g} N below the baseline ({:.4g} N) and rises only {:.3g} N above it: if the "
                                             "machine records compression as negative, pass --negate force",
                                             r.source, fall, baseline, rise));
        throw RecordingError(fmt::format("{}: the recording never reaches contact: its force rises {:.3g} N above the baseline ({:.4g} N), "
                                         "less than {} noise SDs ({:.3g} N) — is it the right file, or was the test started too far away?",
                                         r.source, rise, baseline, o.contact_sigmas, o.contact_sigmas * noise.sigma_N));
    }
    const double thr = baseline + std::max(o.onset_sigmas * noise.sigma_N, o.onset_peak_fraction * rise);
    std::size_t io = 0;
    while (io + 3 < n && !(f[io] > thr && f[io + 1] > thr && f[io + 2] > thr)) ++io;
    // Back up to where the (5-point) smoothed force meets the baseline + 1 SD.
    auto smooth = [&](std::size_t i) {
        double s = 0;
        int c = 0;
        for (std::size_t k = (i >= 2 ? i - 2 : 0); k <= std::min(n - 1, i + 2); ++k, ++c) s += f[k];
        return s / c;
    };
    while (io > 0 && smooth(io - 1) > baseline + noise.sigma_N) --io;
    if (n - io < 10)
        // The rise passed the contact test above, so contact is reached: what is short is the curve
        // after it (too few rows, or too slow a sampling for the test's travel).
        throw RecordingError(fmt::format("{}: only {} samples from contact (at {:.4g} mm) to the end of the recording, fewer than the 10 a "
                                         "comparison needs: sample faster, or give the whole test",
                                         r.source, n - io, x[io]));
    a.onset_mm = x[io];
    a.baseline_N = baseline;
    a.pre_contact_samples = io;
    a.noise = noise;
    // the pre-contact samples kept: as far before the onset as the peak lies after it (x pre_contact_span)
    const std::size_t ip_all = std::max_element(f.begin() + io, f.end()) - f.begin();
    const double keep_mm = o.pre_contact_span * (x[ip_all] - x[io]);
    std::size_t i0 = io;
    while (i0 > 0 && x[i0 - 1] >= x[io] - keep_mm) --i0;
    a.contact_index = io - i0;
    a.baseline_samples_not_kept = std::min(a.baseline_samples, i0);
    if (a.baseline_samples_not_kept > 0)
        a.baseline_not_kept_N = median(std::vector<double>(f.begin(), f.begin() + a.baseline_samples_not_kept)) - baseline;
    for (std::size_t i = i0; i < n; ++i) {
        a.x_mm.push_back(x[i] - a.onset_mm);
        a.force_N.push_back(f[i] - baseline);
        if (!r.time_s.empty()) a.time_s.push_back(r.time_s[i] - r.time_s[io]);
    }
    const auto ip = std::max_element(a.force_N.begin(), a.force_N.end()) - a.force_N.begin();
    a.peak_N = a.force_N[ip];
    a.x_peak_mm = a.x_mm[ip];
    return a;
}

std::vector<double> interpolate(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& at) {
    std::vector<double> out(at.size(), 0.0);
    if (x.empty()) return out;
    std::vector<double> xm(x);
    for (std::size_t i = 1; i < xm.size(); ++i) xm[i] = std::max(xm[i], xm[i - 1]);
    for (std::size_t k = 0; k < at.size(); ++k) {
        const double q = at[k];
        if (q <= xm.front()) {
            out[k] = y.front();
            continue;
        }
        if (q >= xm.back()) {
            out[k] = y.back();
            continue;
        }
        const auto it = std::upper_bound(xm.begin(), xm.end(), q);
        const std::size_t j = it - xm.begin();
        const double x0 = xm[j - 1], x1 = xm[j];
        out[k] = x1 > x0 ? y[j - 1] + (y[j] - y[j - 1]) * (q - x0) / (x1 - x0) : y[j];
    }
    return out;
}

std::string Phases::at(double x) const {
    if (x < toe_end_mm) return "seating/toe";
    if (x < elastic_end_mm) return "elastic rise";
    if (x <= peak_mm) return "approach to peak";
    if (x <= drop_end_mm) return "post-peak drop";
    return "tail";
}

Phases phases_of(const std::vector<double>& x, const std::vector<double>& f) {
    Phases p;
    if (f.empty()) return p;
    // a light smoothing so that noise does not set the boundaries
    std::vector<double> s(f.size());
    const std::size_t h = std::max<std::size_t>(1, f.size() / 200);
    for (std::size_t i = 0; i < f.size(); ++i) {
        double a = 0;
        int c = 0;
        for (std::size_t k = (i >= h ? i - h : 0); k <= std::min(f.size() - 1, i + h); ++k, ++c) a += f[k];
        s[i] = a / c;
    }
    const std::size_t ip = std::max_element(s.begin(), s.end()) - s.begin();
    const double P = s[ip];
    std::size_t i = 0;
    while (i < ip && s[i] < 0.1 * P) ++i;
    p.toe_end_mm = x[i];
    while (i < ip && s[i] < 0.7 * P) ++i;
    p.elastic_end_mm = x[i];
    p.peak_mm = x[ip];
    std::size_t j = ip;
    while (j < s.size() && s[j] >= 0.2 * P) ++j;
    p.drop_end_mm = j < s.size() ? x[j] : x.back() + 1.0;
    return p;
}

std::string Window::describe() const {
    return fmt::format("{}, {:.3g}–{:.3g} mm: the recording carries {:.2g} ± {:.2g} N {} than the simulation", phase, from_mm, to_mm,
                       std::abs(mean_residual_N), se_N, mean_residual_N > 0 ? "more" : "less");
}

std::vector<Window> residual_windows(const std::vector<double>& x, const std::vector<double>& r, const Noise& noise, const Phases& ph,
                                     const AlignOptions& o, const std::vector<double>* model_var) {
    o.validate();
    const std::size_t n = r.size();
    std::vector<Window> out;
    if (n < static_cast<std::size_t>(o.min_window_samples)) return out;
    // smoothed residual: moving average over max(5, n/100) samples
    const std::size_t h = std::max<std::size_t>(2, n / 200);
    std::vector<double> s(n);
    for (std::size_t i = 0; i < n; ++i) {
        double a = 0;
        int c = 0;
        for (std::size_t k = (i >= h ? i - h : 0); k <= std::min(n - 1, i + h); ++k, ++c) a += r[k];
        s[i] = a / c;
    }
    struct Run {
        std::size_t a, b;  // [a, b)
    };
    std::vector<Run> runs;
    std::size_t a = 0;
    for (std::size_t i = 1; i <= n; ++i) {
        const bool cut = i == n || (s[i] > 0) != (s[a] > 0) || ph.at(x[i]) != ph.at(x[a]);
        if (cut) {
            runs.push_back({a, i});
            a = i;
        }
    }
    const double zc = significance_z(runs.size(), o);
    const double eff = noise.efficiency();
    for (const Run& run : runs) {
        const std::size_t m = run.b - run.a;
        if (m < static_cast<std::size_t>(o.min_window_samples)) continue;
        const double mean = std::accumulate(r.begin() + run.a, r.begin() + run.b, 0.0) / m;
        double se2 = noise.sigma_N * noise.sigma_N / std::max(1.0, m * eff);
        if (model_var && model_var->size() == n)
            se2 += std::accumulate(model_var->begin() + run.a, model_var->begin() + run.b, 0.0) / m;
        const double se = std::sqrt(se2);
        const double z = std::abs(mean) / se;
        if (z <= zc) continue;
        Window w;
        w.from_mm = x[run.a];
        w.to_mm = x[run.b - 1];
        w.phase = ph.at(x[run.a]);
        w.mean_residual_N = mean;
        w.se_N = se;
        w.z = z;
        w.samples = m;
        out.push_back(w);
    }
    return out;
}

double significance_z(std::size_t tests, const AlignOptions& o) {
    return std::max(o.min_z, z_upper(o.family_alpha / (2.0 * static_cast<double>(std::max<std::size_t>(1, tests)))));
}

TailTrend tail_trend(const std::vector<double>& x, const std::vector<double>& r, const Noise& noise, const Phases& ph,
                     const AlignOptions& o) {
    TailTrend t;
    const std::size_t n = std::min(x.size(), r.size());
    std::vector<double> tx, ty;
    for (std::size_t i = 0; i < n; ++i)
        if (x[i] > ph.drop_end_mm) tx.push_back(x[i]), ty.push_back(r[i]);
    if (tx.size() < 2 * static_cast<std::size_t>(o.min_window_samples) || !(noise.sigma_N > 0)) return t;
    // weighted least squares with the noise's weight 1/sigma^2: cov11 = sigma^2 / sum (x - mean x)^2
    const std::vector<double> w(tx.size(), 1.0 / (noise.sigma_N * noise.sigma_N));
    double c0 = 0, c1 = 0, cov00 = 0, cov01 = 0, cov11 = 0, chisq = 0;
    gsl_fit_wlinear(tx.data(), 1, w.data(), 1, ty.data(), 1, tx.size(), &c0, &c1, &cov00, &cov01, &cov11, &chisq);
    if (!(std::isfinite(cov11) && cov11 > 0)) return t;
    t.samples = tx.size();
    t.from_mm = tx.front();
    t.to_mm = tx.back();
    t.slope_N_per_mm = c1;
    t.se_N_per_mm = std::sqrt(cov11 / noise.efficiency());
    t.z = t.slope_N_per_mm / t.se_N_per_mm;
    return t;
}

std::string TailTrend::describe() const {
    return fmt::format("tail, {:.3g}–{:.3g} mm, by {:.2g} ± {:.2g} N/mm", from_mm, to_mm, slope_N_per_mm, se_N_per_mm);
}

}  // namespace diagnose

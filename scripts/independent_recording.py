#!/usr/bin/env python3
"""A synthetic testing-machine recording made independently of demcal's code.

It checks `calibrate diagnose` on recordings it has never seen: the effects, the noise and the
export formats are written here from their physics, not taken from demcal's candidates or its
`synthesize-recording`. Python 3, standard library only. Input: a curve.csv from `calibrate
simulate` (displacement_mm, force_N).

    python3 scripts/independent_recording.py curve=sim/curve.csv effect=drift:1.5 noise=2 hz=100 \
        pre=0.4 seed=11 out=rec.csv

Keys (key=value):
  curve    curve.csv of the specimen (required); out: the recording to write (required)
  effect   none | compliance:C_mm_per_N | seating_hyp:s_mm,F_N (a layer closing as s F/(F+F_t)) |
           seating_lin:s_mm,F_N (a slack spring closed at F_t) | friction_max:mu (mu x the largest
           force so far) | drift:N_per_s (load-cell drift, outside demcal's library)
  noise    % of the peak (2); rho: lag-1 autocorrelation of the noise (0); quant: load resolution, N
  hz       sampling rate (required); pre: crosshead travel before contact, mm (0.4); base: offset, N
  speed    mm/min (240); seed: the noise's seed (1); fmt: instron (CSV, N) | zwick (TSV, kN, decimal comma)
"""
import bisect, csv, math, random, sys

def load(path):
    xs, fs = [], []
    with open(path) as f:
        r = csv.DictReader(f)
        for row in r:
            xs.append(float(row["displacement_mm"])); fs.append(float(row["force_N"]))
    return [x - xs[0] for x in xs], fs  # travel from the curve's first sample

def interp(xs, fs, x):
    if x <= xs[0]: return fs[0]
    if x >= xs[-1]: return fs[-1]
    i = bisect.bisect_right(xs, x)
    t = (x - xs[i-1]) / (xs[i] - xs[i-1])
    return fs[i-1] + t * (fs[i] - fs[i-1])

def series(xs, fs, delta, n_fine=20000):
    # crosshead travel = specimen travel + delta(F); the crosshead only advances: solve by a fine march
    top = xs[-1]
    grid = [top * k / n_fine for k in range(n_fine + 1)]
    F = [max(0.0, interp(xs, fs, s)) for s in grid]
    X = [s + delta(f) for s, f in zip(grid, F)]
    def at(x):
        # first specimen state whose crosshead travel reaches x (snap-back after a break)
        for k in range(at.k, len(X)):
            if X[k] >= x:
                at.k = k
                return F[k]
        return F[-1]
    at.k = 0
    return at, X[-1]

def main():
    a = dict(arg.split("=", 1) for arg in sys.argv[1:])
    xs, fs = load(a["curve"])
    rng = random.Random(int(a.get("seed", 1)))
    v = float(a.get("speed", 240)) / 60.0  # mm/s
    hz = float(a["hz"]); pre = float(a.get("pre", 0.4))
    peak = max(fs)
    eff = a.get("effect", "none")
    if eff.startswith("compliance:"):
        C = float(eff.split(":")[1])
        fn, xmax = series(xs, fs, lambda f: C * f)
    elif eff.startswith("seating_hyp:"):  # hyperbolic closure s F/(F+Ft)
        s, ft = map(float, eff.split(":")[1].split(","))
        if ft <= 0: sys.exit("seating_hyp: F_t must be > 0")
        fn, xmax = series(xs, fs, lambda f: s * f / (f + ft))
    elif eff.startswith("seating_lin:"):  # linear slack spring closing at Ft, then rigid
        s, ft = map(float, eff.split(":")[1].split(","))
        if ft <= 0: sys.exit("seating_lin: F_t must be > 0")
        fn, xmax = series(xs, fs, lambda f: s * min(1.0, f / ft))
    elif eff.startswith("friction_max:"):  # mu x running maximum of the cut force
        mu = float(eff.split(":")[1])
        g = []
        m = 0.0
        for f in fs:
            m = max(m, f); g.append(f + mu * m)
        fn, xmax = (lambda x: interp(xs, g, x)), xs[-1]
    elif eff.startswith("drift:"):  # load-cell thermal drift, N per s, out of library
        d = float(eff.split(":")[1])
        fn0 = lambda x: interp(xs, fs, x)
        fn, xmax = fn0, xs[-1]
    else:
        fn, xmax = (lambda x: interp(xs, fs, x)), xs[-1]
    noise = float(a.get("noise", 2)) / 100 * peak
    rho = float(a.get("rho", 0.0))
    base = float(a.get("base", 0.0)); q = float(a.get("quant", 0.0))
    T = (pre + xmax) / v
    n = int(T * hz)
    e = 0.0  # the AR(1) noise starts at 0: its first samples (the baseline) carry (1 - rho^2) of its variance, rising to all of it
    rows = []
    for k in range(n + 1):
        t = k / hz
        x = v * t  # crosshead from start
        f = fn(x - pre) if x > pre else 0.0
        if eff.startswith("drift:"): f += d * t
        e = rho * e + math.sqrt(1 - rho * rho) * rng.gauss(0, noise)
        y = f + base + e
        if q > 0: y = round(y / q) * q
        rows.append((t, x, y))
    fmt = a.get("fmt", "instron")
    with open(a["out"], "w", encoding="utf-8") as out:
        out.write("# SYNTHETIC recording made by scripts/independent_recording.py (not a laboratory test)\n")
        out.write("# how it was made: " + " ".join(k + "=" + v for k, v in a.items() if k != "out") + "\n")
        if fmt == "zwick":
            # time to the ms, as such exports give it (at 60 Hz the steps jitter by up to 0.5 ms)
            out.write("Prüfzeit\tStandardkraft\tTraversenweg\ns\tkN\tmm\n")
            for t, x, y in rows:
                out.write(f"{t:.3f}".replace(".", ",") + "\t" + f"{y/1000:.6f}".replace(".", ",") + "\t" + f"{x:.4f}".replace(".", ",") + "\n")
        else:
            out.write(f"# speed: {a.get('speed', '240')} mm/min\n")
            out.write("Time,Extension,Load\n(sec),(mm),(N)\n")
            for t, x, y in rows:
                out.write(f"{t:.4f},{x:.5f},{y:.4f}\n")

main()

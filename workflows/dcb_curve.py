#!/usr/bin/python3
"""Load-opening curve of a DCB run against modified beam theory.

    /usr/bin/python3 workflows/dcb_curve.py RESULTS_DIR [--check] [--out PNG]

Reads RESULTS_DIR/history.csv of a double cantilever beam run
(examples/dcb/dcb.toml: the load is the reaction R.upper_end.y of the upper
arm's load block, its CFC-filtered copy R.upper_end.y.CFC<class>, the
opening upper_end.uy - lower_end.uy of the probes at the loaded ends) and
compares it with the modified beam theory of docs/verification.md
(Williams' root-rotation correction chi):

    before propagation  P = 3 E11 I delta / (2 (a0 + chi H)^3)
    propagation         P = sqrt(GIc b E11 I) / (a + chi H),
                        delta = 2 P (a + chi H)^3 / (3 E11 I)

with I = b H^3 / 12, chi = sqrt(E11 / (11 G13) (3 - 2 (Gamma / (1 + Gamma))^2)),
Gamma = 1.18 sqrt(E11 E22) / G13. Prints the initial stiffness (least
squares through the origin over 20-80% of the critical opening, raw load),
the peak load (raw and filtered), and the filtered load on the propagation
branch (from 1.2 x the critical opening to 0.1 mm before the last) against
the theory; writes RESULTS_DIR/dcb_curve.png (or --out). The defaults are
the example's specimen and AS4/PEEK; another specimen passes its own
(--arm, --width, --crack, --GIc, --E11, --E22, --G13, probe and load names).

--check asserts the comparison within limits of about 3 x the differences
measured on the example (4 cells through each arm, CFC 600; see LIMITS)
and exits 1 with a line "FAILED: ..." per failed check.
"""
import argparse
import math
import os
import sys

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# name: (limit, measured on examples/dcb/dcb.toml, what); about 3 x measured.
LIMITS = {
    # CST triangles are stiff in bending: 10.9% with 4 cells per arm in the
    # verification (test_delamination.cpp), falling as (1/layers)^2.
    "stiffness": (0.32, 0.107, "|FE / theory - 1| of the initial stiffness"),
    # The cohesive zone's peak lies above the LEFM peak; CFC 600 keeps it.
    "peak": (0.12, 0.040, "|FE / theory - 1| of the filtered peak load"),
    "branch_mean": (0.11, 0.037, "|mean of FE / theory - 1| of the filtered load on the branch"),
}


class Theory:
    """Modified beam theory of the DCB (shared/reference/verification.md)."""

    def __init__(self, E11, E22, G13, H, b, a0, GIc):
        gamma = 1.18 * math.sqrt(E11 * E22) / G13
        r = gamma / (1 + gamma)
        self.chi = math.sqrt(E11 / (11 * G13) * (3 - 2 * r * r))
        self.chiH = self.chi * H
        self.EI = E11 * b * H ** 3 / 12
        self.a0 = a0
        self.K = math.sqrt(GIc * b * self.EI)  # P (a + chi H) on the branch
        A0 = a0 + self.chiH
        self.critical_load = self.K / A0
        self.critical_opening = 2 * self.critical_load * A0 ** 3 / (3 * self.EI)
        self.stiffness = self.critical_load / self.critical_opening

    def linear(self, d):
        return self.stiffness * np.asarray(d, dtype=float)

    def branch_A(self, d):
        """a + chi H on the propagation branch at opening d."""
        return np.sqrt(3 * self.EI * np.maximum(np.asarray(d, dtype=float), 0) / (2 * self.K))

    def propagation(self, d):
        return self.K / np.maximum(self.branch_A(d), 1e-300)

    def load(self, d):
        d = np.asarray(d, dtype=float)
        return np.where(d <= self.critical_opening, self.linear(d), self.propagation(d))

    def crack(self, d):
        return np.maximum(self.a0, self.branch_A(d) - self.chiH)


def read_history(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.shape[0] < 2:
        sys.exit(f"{path}: fewer than 2 rows")
    return {h: data[:, i] for i, h in enumerate(header)}


def column(h, name, path):
    if name not in h:
        sys.exit(f"{path}: no column {name} (columns: {', '.join(h)})")
    return h[name]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", help="output folder of `fdem run` (with history.csv)")
    ap.add_argument("--check", action="store_true", help="assert the comparison (see LIMITS)")
    ap.add_argument("--out", help="the plot (default RESULTS/dcb_curve.png)")
    ap.add_argument("--upper", default="upper_end", help="probe at the upper arm's loaded end")
    ap.add_argument("--lower", default="lower_end", help="probe at the lower arm's loaded end")
    ap.add_argument("--load", default="R.upper_end.y", help="load column (the upper load block's reaction)")
    ap.add_argument("--arm", type=float, default=1.5, help="arm thickness H, mm")
    ap.add_argument("--width", type=float, default=25.0, help="width b (the parts' thickness), mm")
    ap.add_argument("--crack", type=float, default=25.0, help="initial crack length a0, mm")
    ap.add_argument("--GIc", type=float, default=0.969, help="mode I fracture energy, N/mm")
    ap.add_argument("--E11", type=float, default=122700.0, help="bending modulus, MPa")
    ap.add_argument("--E22", type=float, default=10100.0, help="transverse modulus, MPa")
    ap.add_argument("--G13", type=float, default=5500.0, help="transverse shear modulus, MPa")
    a = ap.parse_args()

    path = os.path.join(a.results, "history.csv")
    if not os.path.isfile(path):
        sys.exit(f"{path} does not exist")
    h = read_history(path)
    opening = column(h, f"{a.upper}.uy", path) - column(h, f"{a.lower}.uy", path)
    load = column(h, a.load, path)
    filtered_names = [k for k in h if k.startswith(a.load + ".CFC")]
    if not filtered_names:
        sys.exit(f"{path}: no filtered column {a.load}.CFC<class> (set output.filter_cfc)")
    fname = filtered_names[0]
    filt = h[fname]
    th = Theory(a.E11, a.E22, a.G13, a.arm, a.width, a.crack, a.GIc)
    dc, Pc = th.critical_opening, th.critical_load

    failures = []

    def expect(ok, msg):
        if not ok:
            failures.append(msg)
        return ok

    print(f"modified beam theory: chi = {th.chi:.4f} (chi H = {th.chiH:.4f} mm), critical load "
          f"{Pc:.2f} N at an opening of {dc:.4f} mm, stiffness {th.stiffness:.3f} N/mm")

    # Initial stiffness, raw load (many rows: the least squares filter it).
    m = (opening >= 0.2 * dc) & (opening <= 0.8 * dc)
    stiff = np.sum(opening[m] * load[m]) / np.sum(opening[m] ** 2) if m.sum() >= 10 else float("nan")
    expect(m.sum() >= 10, f"stiffness: only {m.sum()} rows between 20% and 80% of the critical opening")
    ratio_k = stiff / th.stiffness
    print(f"initial stiffness: {stiff:.3f} N/mm over openings {0.2 * dc:.3f}-{0.8 * dc:.3f} mm "
          f"({m.sum()} rows), theory {th.stiffness:.3f}: ratio {ratio_k:.4f}")

    # Peak load.
    i_raw, i_f = int(np.argmax(load)), int(np.argmax(filt))
    ratio_p = filt[i_f] / Pc
    print(f"peak load: {fname} {filt[i_f]:.2f} N at {opening[i_f]:.4f} mm (ratio {ratio_p:.4f}), "
          f"raw {load[i_raw]:.2f} N at {opening[i_raw]:.4f} mm (ratio {load[i_raw] / Pc:.4f}); "
          f"theory {Pc:.2f} N at {dc:.4f} mm")

    # Propagation branch.
    d_end = opening.max() - 0.1
    br = (opening >= 1.2 * dc) & (opening <= d_end)
    expect(br.sum() > 20, f"branch: {br.sum()} rows between 1.2 x the critical opening "
                          f"({1.2 * dc:.3f} mm) and {d_end:.3f} mm, need more than 20 (the run "
                          "must go past the peak)")
    if br.sum() > 0:
        p_th = th.propagation(opening[br])
        err = filt[br] / p_th - 1
        raw_err = load[br] / p_th - 1
        branch_mean, branch_worst = float(err.mean()), float(np.abs(err).max())
        print(f"propagation branch, openings {1.2 * dc:.3f}-{d_end:.3f} mm ({br.sum()} rows): "
              f"filtered / theory - 1 mean {branch_mean:+.4f}, worst {branch_worst:.4f}; "
              f"raw mean {raw_err.mean():+.4f}, rms {np.sqrt(np.mean(raw_err ** 2)):.4f}")
        print("  opening mm   load N (filtered)   theory N   FE/theory   crack mm (theory)")
        for d in np.linspace(1.2 * dc, d_end, 6):
            j = int(np.argmin(np.abs(opening - d)))
            p = float(th.propagation(opening[j]))
            print(f"  {opening[j]:10.3f}   {filt[j]:17.2f}   {p:8.2f}   {filt[j] / p:9.4f}   "
                  f"{float(th.crack(opening[j])):8.2f}")
    else:
        branch_mean = branch_worst = float("nan")

    # The plot.
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    ax.plot(opening, load, color="0.75", lw=0.5, label=f"fdem, raw ({a.load})")
    ax.plot(opening, filt, color="C0", lw=1.2, label=f"fdem, filtered ({fname})")
    d_max = max(float(opening.max()), dc)
    d_lin = np.linspace(0, dc, 50)
    d_br = np.linspace(dc, d_max, 200)
    ax.plot(d_lin, th.linear(d_lin), "k--", lw=1.2, label="beam theory, before propagation")
    ax.plot(d_br, th.propagation(d_br), "k:", lw=1.6, label="beam theory, propagation branch")
    if br.sum() > 0:
        ax.axvspan(1.2 * dc, d_end, color="C2", alpha=0.08, label="branch compared")
    ax.set_xlabel("opening (mm)")
    ax.set_ylabel("load (N)")
    ax.set_title(f"DCB: stiffness x{ratio_k:.3f}, filtered peak x{ratio_p:.3f}, "
                 f"branch {100 * branch_mean:+.1f}% of theory", fontsize=10)
    ax.set_xlim(0, d_max * 1.02)
    ax.set_ylim(0, max(1.6 * Pc, 1.05 * float(np.nanmax(filt))))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    out = a.out or os.path.join(a.results, "dcb_curve.png")
    tmp = out + ".part.png"
    fig.savefig(tmp, dpi=130)
    os.replace(tmp, out)
    print(f"wrote {out}")

    if a.check:
        values = {"stiffness": ratio_k - 1, "peak": ratio_p - 1, "branch_mean": branch_mean}
        for name, (limit, measured, what) in LIMITS.items():
            v = values[name]
            if expect(math.isfinite(v) and abs(v) <= limit,
                      f"{name}: {what} = {abs(v):.4f} > {limit} (measured {measured})"):
                print(f"ok: {name}: {what} = {abs(v):.4f} <= {limit} (measured {measured})")
        for f in failures:
            print(f"FAILED: {f}")
        if failures:
            sys.exit(1)
        print("all DCB checks passed")
    elif failures:
        for f in failures:
            print(f"warning: {f}")


if __name__ == "__main__":
    main()

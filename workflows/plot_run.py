#!/usr/bin/python3
"""Plot the time histories and the energy audit of an fdem run.

    /usr/bin/python3 workflows/plot_run.py RESULTS_DIR [--component uy]

Writes RESULTS_DIR/history.png (probe displacements over time) and
RESULTS_DIR/energy.png (kinetic, strain, dissipated, external work and the
relative energy error), and prints the peak of each probe.
"""
import argparse
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        sys.exit(f"{path}: no data rows")
    head = rows[0]
    cols = {h: [] for h in head}
    for r in rows[1:]:
        for h, v in zip(head, r):
            cols[h].append(float(v))
    return cols


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", help="output folder of `fdem run`")
    ap.add_argument("--component", default="uy", help="probe quantity to plot (ux, uy, vx, vy, ax, ay)")
    a = ap.parse_args()
    hist = read_csv(os.path.join(a.results, "history.csv"))
    ener = read_csv(os.path.join(a.results, "energy.csv"))

    t_us = [t * 1e6 for t in hist["time"]]
    fig, ax = plt.subplots(figsize=(7, 4))
    for key in hist:
        if key.endswith("." + a.component):
            vals = hist[key]
            ax.plot(t_us, vals, label=key)
            i = max(range(len(vals)), key=lambda k: abs(vals[k]))
            print(f"{key}: peak {vals[i]:.6g} at t = {t_us[i]:.4g} us")
    ax.set_xlabel("time [us]")
    unit = {"u": "mm", "v": "mm/s", "a": "mm/s^2"}.get(a.component[0], "")
    ax.set_ylabel(f"{a.component} [{unit}]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(a.results, "history.png"), dpi=120)

    te = [t * 1e6 for t in ener["time"]]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for key in ("kinetic", "strain", "contact", "dissipated", "external_work"):
        if any(v != 0 for v in ener[key]):
            ax1.plot(te, ener[key], label=key)
    ax1.set_ylabel("energy [N mm]")
    ax1.grid(True, alpha=0.3)
    ax1.legend()
    ax2.semilogy(te, [max(e, 1e-16) for e in ener["energy_error"]])
    ax2.set_xlabel("time [us]")
    ax2.set_ylabel("energy error")
    ax2.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(a.results, "energy.png"), dpi=120)
    print(f"final energy error {ener['energy_error'][-1]:.3g}; plots in {a.results}")


if __name__ == "__main__":
    main()

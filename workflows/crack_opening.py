#!/usr/bin/python3
"""Opening of an initial crack from the probes on its two faces.

    /usr/bin/python3 workflows/crack_opening.py RESULTS_DIR [--threshold 0.001]

Reads RESULTS_DIR/history.csv, pairs every probe NAME_lower.uy with
NAME_upper.uy (the two faces of the crack, probes with a `body` key), and
prints, for each pair, the time at which the faces separate (opening
uy_upper - uy_lower first above the threshold, mm) and the largest opening.
Writes RESULTS_DIR/crack_opening.png and prints bond counts from run.json.
"""
import argparse
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", help="output folder of `fdem run`")
    ap.add_argument("--threshold", type=float, default=1e-3, help="opening that counts as separated, mm")
    a = ap.parse_args()
    with open(os.path.join(a.results, "history.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{a.results}/history.csv: no rows")
    names = sorted({k[: -len("_lower.uy")] for k in rows[0] if k.endswith("_lower.uy")})
    names = [n for n in names if f"{n}_upper.uy" in rows[0]]
    if not names:
        sys.exit(f"{a.results}/history.csv: no NAME_lower.uy / NAME_upper.uy probe pairs")
    t_us = [float(r["time"]) * 1e6 for r in rows]
    fig, ax = plt.subplots(figsize=(7, 4))
    for n in names:
        op = [float(r[f"{n}_upper.uy"]) - float(r[f"{n}_lower.uy"]) for r in rows]
        sep = next((t for t, o in zip(t_us, op) if o > a.threshold), None)
        imax = max(range(len(op)), key=lambda i: op[i])
        when = f"{sep:.1f} us" if sep is not None else "never"
        print(f"{n}: faces separate (opening > {a.threshold:g} mm) at {when}; "
              f"largest opening {op[imax]:.4g} mm at {t_us[imax]:.1f} us")
        ax.plot(t_us, op, label=n)
    ax.axhline(a.threshold, color="grey", lw=0.8, ls="--")
    ax.set_xlabel("time [us]")
    ax.set_ylabel("crack opening [mm]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(a.results, "crack_opening.png"), dpi=120)
    run = os.path.join(a.results, "run.json")
    if os.path.exists(run):
        with open(run) as f:
            b = json.load(f).get("bonds")
        if b:
            print(f"bonds: {b['total']} in all, {b['intact']} intact, {b['softening']} softening, "
                  f"{b['failed']} failed (initial crack included)")


if __name__ == "__main__":
    main()

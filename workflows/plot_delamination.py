#!/usr/bin/python3
"""Plot the DCB and ENF verification curves against beam theory.

    /usr/bin/python3 workflows/plot_delamination.py DIR

Reads DIR/dcb_layers*.csv and DIR/enf_layers*.csv (written by the test
programs test_verification_delamination[_long]: columns t_s, delta_mm,
load_N, crack_mm, fracture_Nmm, load_theory_N, and for the ENF
load_corrected_N) and
writes DIR/dcb.png and DIR/enf.png: the load-opening (load-deflection)
curve of every mesh with the beam-theory curve (ENF: also corrected beam
theory, crack length a + 0.42 chi h), and the crack length against the
opening. Exits non-zero when a specimen has no curve.
"""
import csv
import glob
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{path}: no data rows")
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def plot(folder, specimen, title, xlabel):
    files = sorted(glob.glob(os.path.join(folder, f"{specimen}_layers*.csv")),
                   key=lambda p: int(re.search(r"layers(\d+)", p).group(1)))
    if not files:
        sys.exit(f"{folder}: no {specimen}_layers*.csv (run the verification tests first)")
    fig, (ax, axc) = plt.subplots(1, 2, figsize=(11, 4.2))
    theory = None
    for path in files:
        c = read(path)
        layers = re.search(r"layers(\d+)", path).group(1)
        ax.plot(c["delta_mm"], c["load_N"], lw=0.9, label=f"fdem, {layers} cells per arm")
        axc.plot(c["delta_mm"], c["crack_mm"], lw=0.9, label=f"{layers} cells per arm")
        if theory is None or len(c["delta_mm"]) > len(theory[0]):
            theory = (c["delta_mm"], c["load_theory_N"], c.get("load_corrected_N"))
    ax.plot(theory[0], theory[1], "k--", lw=1.3, label="beam theory")
    if theory[2] is not None:
        ax.plot(theory[0], theory[2], "k:", lw=1.3,
                label="corrected beam theory (a + 0.42 chi h)")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("load (N)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    axc.set_xlabel(xlabel)
    axc.set_ylabel("crack length (mm)")
    axc.grid(alpha=0.3)
    axc.legend(fontsize=8)
    fig.tight_layout()
    out = os.path.join(folder, f"{specimen}.png")
    tmp = out + ".part.png"
    fig.savefig(tmp, dpi=130)
    os.replace(tmp, out)
    print(f"wrote {out} ({len(files)} meshes)")


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    folder = sys.argv[1]
    plot(folder, "dcb", "DCB, mode I (AS4/PEEK)", "opening (mm)")
    plot(folder, "enf", "ENF, mode II (AS4/PEEK)", "load-point deflection (mm)")


if __name__ == "__main__":
    main()

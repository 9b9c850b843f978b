#!/usr/bin/python3
"""Check the ply failure of a plate case run (examples/plate_impact).

    check_plate_failure.py DIR --fracture-energy G --angles A1,A2,... --plies P,Q
                           --ratio LO HI --cracks N [--max-abrupt-release R]

On the output folder DIR of a completed 3D run whose parts 0, 1, ... are the
DE plies 1, 2, ... of fibre angles A1, A2, ... (deg; wedges, as in
plate.toml), at the last frame of results.h5:

  - every failed cell (failed >= 1) failed in the matrix mode
    (failure_mode 2) with a softening fraction of 1, and each ply of --plies
    (1-based) has a failed cell and a cracked one (failed = 2: its crack is
    open); run.json's fracture.cracks is at least N;
  - the energy the failure law dissipated (run.json dissipated.plastic, equal
    to energy.csv's last row) per unit band area of the failed cells is
    between LO and HI times G: the band area of a cell is V / l_c, its
    volume over its band width across a matrix crack (the extent of its
    nodes across the fibres in the ply plane, band_width = "across_crack"),
    so a failed cell alone has dissipated G V / l_c;
  - with --max-abrupt-release, run.json's dissipated.abrupt_release is at
    most R times the external work.

Exit 0 if all hold, 1 with the failures otherwise.
"""

import argparse
import math
import os
import sys

import h5py
import numpy as np

from run_record import completed_run


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir")
    ap.add_argument("--fracture-energy", type=float, required=True, help="matrix G_f, N/mm")
    ap.add_argument("--angles", required=True, help="fibre angle of parts 0, 1, ... (deg)")
    ap.add_argument("--plies", required=True, help="plies (1-based) that must have failed and cracked cells")
    ap.add_argument("--ratio", type=float, nargs=2, required=True)
    ap.add_argument("--cracks", type=int, required=True)
    ap.add_argument("--max-abrupt-release", type=float)
    a = ap.parse_args()
    angles = [float(x) for x in a.angles.split(",")]
    plies = [int(x) for x in a.plies.split(",")]
    failures = []

    run, plastic, last = completed_run(a.dir, failures)

    with h5py.File(os.path.join(a.dir, "results.h5"), "r") as h5:
        step = h5["step"][max(h5["step"].keys(), key=int)]
        mesh = h5["mesh"][max(h5["mesh"].keys(), key=int)]
        X = mesh["geometry"][...]
        topo = mesh["topology"][...]
        off = mesh["offsets"][...]
        part = mesh["part"][...]
        failed = np.rint(step["failed"][...]).astype(int)
        mode = np.rint(step["failure_mode"][...]).astype(int)
        soft = step["softening"][...]

    cells = np.flatnonzero(failed >= 1)
    band_area = 0.0
    for c in cells:
        p = int(part[c])
        if not 0 <= p < len(angles) or off[c + 1] - off[c] != 7:
            failures.append(f"failed cell {c} of part {p}: not a wedge of a ply in --angles")
            continue
        nodes = topo[off[c] + 1:off[c + 1]]
        tri = X[nodes[:3], :2]
        e1, e2 = tri[1] - tri[0], tri[2] - tri[0]
        volume = 0.5 * abs(e1[0] * e2[1] - e1[1] * e2[0]) * np.ptp(X[nodes, 2])
        t = math.radians(angles[p])
        lc = np.ptp(X[nodes, :2] @ np.array([-math.sin(t), math.cos(t)]))
        band_area += volume / lc
    for q in plies:
        s = part[cells] == q - 1
        print(f"ply {q}: {int(s.sum())} failed cells, {int((failed[cells][s] == 2).sum())} cracked")
        if not s.any():
            failures.append(f"ply {q}: no failed cell")
        elif not (failed[cells][s] == 2).any():
            failures.append(f"ply {q}: no cracked cell (failed = 2)")
    if np.any(mode[cells] != 2):
        failures.append(f"failed cells of another mode than matrix: modes {sorted(set(mode[cells].tolist()))}")
    if np.any(soft[cells] != 1.0):
        failures.append("a failed cell with a softening fraction below 1")
    cracks = run.get("fracture", {}).get("cracks", 0)
    print(f"{len(cells)} failed cells, band area {band_area:.4g} mm^2; run.json: {cracks} cracks")
    if cracks < a.cracks:
        failures.append(f"run.json: {cracks} cracks, fewer than {a.cracks}")

    r = plastic / (a.fracture_energy * band_area) if band_area > 0 else 0.0
    print(f"dissipated by ply failure {plastic:.6g} N mm = {r:.4f} x G x band area (G {a.fracture_energy:g} N/mm)")
    if not (plastic > 0 and a.ratio[0] <= r <= a.ratio[1]):
        failures.append(f"dissipated {r:.4f} x G x band area, outside [{a.ratio[0]:g}, {a.ratio[1]:g}]")

    if a.max_abrupt_release is not None:
        abrupt = run["dissipated"].get("abrupt_release", 0.0)
        work = float(last["external_work"])
        print(f"abrupt_release {abrupt:.4g} N mm ({abrupt / work:.3g} of the external work {work:.4g})")
        if not abs(abrupt) <= a.max_abrupt_release * work:
            failures.append(f"abrupt_release {abrupt:.4g} N mm above {a.max_abrupt_release:g} x the external work")

    for msg in failures:
        print("FAILED: " + msg)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

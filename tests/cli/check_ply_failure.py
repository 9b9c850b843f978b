#!/usr/bin/python3
"""Check that a run with an intra-ply failure law failed and cracked as it should.

    check_ply_failure.py DIR --crack-area A --fracture-energy G --dissipation LO HI
                         --fragments N --mode fibre|matrix

On the output folder DIR of a completed run (check_outputs.py checks its
files): the energy the failure law dissipated (run.json's
dissipated.plastic, the same as energy.csv's last row) per unit crack area A
is between LO and HI times the fracture energy G (a crack through the body
dissipates at least G A); run.json's fracture.fragments is at least N; the
last frame of results.h5 has failed cells, every one of them failed in the
given mode (its failure_mode field: 1 fibre, 2 matrix) with a softening
fraction of 1. Exit 0 if all hold, 1 with the failures otherwise.
"""

import argparse
import os
import sys

import h5py
import numpy as np

from run_record import completed_run


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir")
    ap.add_argument("--crack-area", type=float, required=True)
    ap.add_argument("--fracture-energy", type=float, required=True)
    ap.add_argument("--dissipation", type=float, nargs=2, required=True)
    ap.add_argument("--fragments", type=int, required=True)
    ap.add_argument("--mode", choices=["fibre", "matrix"], required=True)
    a = ap.parse_args()
    failures = []
    run, plastic, _ = completed_run(a.dir, failures)
    ratio = plastic / (a.crack_area * a.fracture_energy)
    print(f"dissipated {plastic:.6g} N mm = {ratio:.4f} x G A "
          f"(G {a.fracture_energy:g} N/mm, A {a.crack_area:g} mm^2)")
    if not (a.dissipation[0] <= ratio <= a.dissipation[1]):
        failures.append(f"dissipated {ratio:.4f} x G A, outside [{a.dissipation[0]:g}, "
                        f"{a.dissipation[1]:g}]")
    fragments = run.get("fracture", {}).get("fragments", 1)
    print(f"fragments {fragments}")
    if fragments < a.fragments:
        failures.append(f"run.json: {fragments} fragments, fewer than {a.fragments}")
    with h5py.File(os.path.join(a.dir, "results.h5"), "r") as h5:
        steps = sorted(h5["step"].keys(), key=int)
        g = h5["step"][steps[-1]]
        failed = np.asarray(g["failed"])
        mode = np.asarray(g["failure_mode"])
        soft = np.asarray(g["softening"])
    want = 1 if a.mode == "fibre" else 2
    n = int((failed > 0).sum())
    print(f"last frame: {n} failed cells, modes {sorted(set(mode[failed > 0].tolist()))}")
    if n == 0:
        failures.append("results.h5: no failed cell in the last frame")
    if np.any(mode[failed > 0] != want):
        failures.append(f"results.h5: failed cells of another mode than {a.mode}")
    if np.any(soft[failed > 0] != 1.0):
        failures.append("results.h5: a failed cell with a softening fraction below 1")
    for msg in failures:
        print("FAILED: " + msg)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

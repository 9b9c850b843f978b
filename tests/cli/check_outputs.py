#!/usr/bin/python3
"""Check that an fdem output folder holds complete, consistent, finite files.

    check_outputs.py DIR --status completed|diverged|interrupted [--probes a,b]

Checks (see docs/output.md):
  * results.xdmf, results.h5, history.csv, energy.csv, run.json exist and no
    *.part file is left;
  * run.json parses, has the documented keys and the expected status
    ("diverged" also needs diverged_at_step and message);
  * energy.csv has the documented header (14 columns, then one
    fracture.<interface> column per bonded interface), every row is finite,
    steps increase, and dissipated = damping + friction + fracture +
    topology + plastic; history.csv has "step,time", 6 columns per probe, then
    R.<group>.x, R.<group>.y pairs, and finite rows; both have run.json's
    history_rows rows;
  * results.h5 opens with h5py, every dataset is finite, every /step/<i>
    has the attributes time, step, mesh and fields that fit its mesh, frame
    steps strictly increase (no frame written twice);
    run.json's frames equals the number of /step groups;
  * results.xdmf is well-formed XML whose every DataItem names an existing
    dataset of results.h5 with the declared dimensions, one grid per frame.

Needs h5py and numpy: run it with /usr/bin/python3 (a pyenv python3 on PATH
may lack them). Exit 0 if all checks pass, 1 with the failures otherwise.
"""

import argparse
import csv
import json
import math
import os
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np

ENERGY_HEADER = [
    "step", "time", "dt", "kinetic", "strain", "contact", "dissipated", "external_work",
    "energy_error", "damping", "friction", "fracture", "topology", "plastic",
]
RUN_JSON_KEYS = [
    "version", "model", "title", "status", "steps", "end_time", "wall_time_s",
    "element_updates_per_second", "final_energy_error", "max_energy_error", "stable_dt", "dt",
    "nodes", "elements", "threads", "frames", "history_rows", "memory_bytes", "critical_element",
]
FILES = ["results.xdmf", "results.h5", "history.csv", "energy.csv", "run.json"]


class Checker:
    def __init__(self):
        self.failures = []

    def expect(self, cond, msg):
        if not cond:
            self.failures.append(msg)
        return cond


def finite_number(text):
    try:
        v = float(text)
    except ValueError:
        return False
    return math.isfinite(v)


def read_csv(c, path, header=None, min_columns=2):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    name = os.path.basename(path)
    if not c.expect(len(rows) >= 1, f"{name}: empty file"):
        return [], []
    head, body = rows[0], rows[1:]
    if header is not None:
        c.expect(head == header, f"{name}: header {','.join(head)} is not {','.join(header)}")
    c.expect(len(head) >= min_columns, f"{name}: header has {len(head)} columns")
    c.expect(len(body) >= 1, f"{name}: no data rows")
    prev_step = None
    for i, r in enumerate(body, start=2):
        if not c.expect(len(r) == len(head),
                        f"{name}:{i}: {len(r)} fields, header has {len(head)} (truncated row?)"):
            continue
        bad = [f"{h}={v}" for h, v in zip(head, r) if not finite_number(v)]
        c.expect(not bad, f"{name}:{i}: non-finite or non-numeric values: {', '.join(bad[:4])}")
        if finite_number(r[0]):
            step = int(float(r[0]))
            if prev_step is not None:
                c.expect(step > prev_step, f"{name}:{i}: step {step} after step {prev_step}")
            prev_step = step
    with open(path, "rb") as f:
        data = f.read()
    c.expect(data.endswith(b"\n"), f"{name}: last line is not terminated (truncated file?)")
    return head, body


def check_h5(c, path):
    """Returns {frame index: (time, step, mesh)} and the set of dataset shapes."""
    shapes = {}
    frames = {}
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        c.expect(False, f"results.h5: cannot open: {e}")
        return frames, shapes
    with f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                data = obj[...]
                shapes["/" + name] = data.shape
                if data.dtype.kind == "f":
                    c.expect(np.isfinite(data).all(),
                             f"results.h5: /{name} has {np.count_nonzero(~np.isfinite(data))} "
                             "non-finite values")
        f.visititems(visit)
        if not c.expect("mesh" in f and "0" in f["mesh"], "results.h5: no /mesh/0"):
            return frames, shapes
        meshes = {}
        for k, g in f["mesh"].items():
            for d in ("geometry", "topology", "part"):
                c.expect(d in g, f"results.h5: /mesh/{k}/{d} is missing")
            if all(d in g for d in ("geometry", "topology", "part")):
                nn, nc = g["geometry"].shape[0], g["topology"].shape[0]
                c.expect(g["geometry"].shape == (nn, 2), f"/mesh/{k}/geometry shape")
                c.expect(g["topology"].shape == (nc, 3), f"/mesh/{k}/topology shape")
                c.expect(g["part"].shape == (nc,), f"/mesh/{k}/part shape")
                top = g["topology"][...]
                c.expect(top.min() >= 0 and top.max() < nn,
                         f"/mesh/{k}/topology refers to nodes outside 0..{nn - 1}")
                meshes[int(k)] = (nn, nc)
        if not c.expect("step" in f, "results.h5: no /step group (no frame)"):
            return frames, shapes
        for k, g in f["step"].items():
            ok = all(a in g.attrs for a in ("time", "step", "mesh"))
            if not c.expect(ok, f"results.h5: /step/{k} lacks time/step/mesh attributes"):
                continue
            t, s, m = float(g.attrs["time"]), int(g.attrs["step"]), int(g.attrs["mesh"])
            frames[int(k)] = (t, s, m)
            if not c.expect(m in meshes, f"/step/{k} refers to mesh {m}, which does not exist"):
                continue
            nn, nc = meshes[m]
            for field, ds in g.items():
                if field in ("displacement", "velocity"):
                    c.expect(ds.shape == (nn, 3), f"/step/{k}/{field} shape {ds.shape}")
                elif field in ("stress", "strain"):
                    c.expect(ds.shape == (nc, 6), f"/step/{k}/{field} shape {ds.shape}")
        idx = sorted(frames)
        c.expect(idx == list(range(len(idx))), f"results.h5: /step indices {idx} not 0..n-1")
        steps = [frames[i][1] for i in idx]
        dup = sorted({a for a, b in zip(steps, steps[1:]) if b <= a})
        c.expect(not dup, f"results.h5: frame steps not strictly increasing (step {dup[:3]} "
                          "written twice or out of order)")
        times = [frames[i][0] for i in idx]
        c.expect(all(a <= b for a, b in zip(times, times[1:])), "frame times decrease")
    return frames, shapes


def check_xdmf(c, path, frames, shapes):
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        c.expect(False, f"results.xdmf: not well-formed XML: {e}")
        return
    grids = root.findall("./Domain/Grid/Grid")
    c.expect(len(grids) == len(frames),
             f"results.xdmf: {len(grids)} time grids, results.h5 has {len(frames)} frames")
    for item in root.iter("DataItem"):
        ref = (item.text or "").strip()
        c.expect(ref.startswith("results.h5:"), f"results.xdmf: DataItem {ref} not in results.h5")
        ds = ref.split(":", 1)[-1]
        if not c.expect(ds in shapes, f"results.xdmf: {ds} is not a dataset of results.h5"):
            continue
        dims = tuple(int(x) for x in item.get("Dimensions", "").split())
        c.expect(dims == shapes[ds], f"results.xdmf: {ds} declared {dims}, is {shapes[ds]}")
    for i, g in enumerate(grids):
        t = g.find("Time")
        if c.expect(t is not None, f"results.xdmf: grid {i} has no Time") and i in frames:
            c.expect(abs(float(t.get("Value")) - frames[i][0]) <= 1e-12 * max(1.0, abs(frames[i][0])),
                     f"results.xdmf: grid {i} time {t.get('Value')} != h5 {frames[i][0]}")


def check(out_dir, status, probes=None):
    c = Checker()
    if not c.expect(os.path.isdir(out_dir), f"{out_dir} is not a folder"):
        return c.failures
    left = sorted(f for f in os.listdir(out_dir) if f.endswith(".part"))
    c.expect(not left, f"temporary files left: {', '.join(left)}")
    present = [c.expect(os.path.isfile(os.path.join(out_dir, f)), f"{f} is missing") for f in FILES]
    if not all(present):
        return c.failures

    with open(os.path.join(out_dir, "run.json")) as f:
        try:
            run = json.load(f)
        except json.JSONDecodeError as e:
            c.expect(False, f"run.json: invalid JSON: {e}")
            return c.failures
    missing = [k for k in RUN_JSON_KEYS if k not in run]
    c.expect(not missing, f"run.json: keys missing: {', '.join(missing)}")
    c.expect(run.get("status") == status, f"run.json: status {run.get('status')!r}, not {status!r}")
    if status == "diverged":
        c.expect(isinstance(run.get("diverged_at_step"), int), "run.json: no diverged_at_step")
        c.expect("diverged at step" in run.get("message", ""), "run.json: no divergence message")
    elif status == "interrupted":
        c.expect("interrupted by signal" in run.get("message", ""), "run.json: no interrupt message")
    else:
        c.expect("diverged_at_step" not in run, "run.json: diverged_at_step in a completed run")

    ehead, erows = read_csv(c, os.path.join(out_dir, "energy.csv"))
    if ehead:
        n = len(ENERGY_HEADER)
        c.expect(ehead[:n] == ENERGY_HEADER,
                 f"energy.csv: header {','.join(ehead[:n])} is not {','.join(ENERGY_HEADER)}")
        c.expect(all(h.startswith("fracture.") for h in ehead[n:]),
                 f"energy.csv: unexpected columns {','.join(ehead[n:])}")
        for r in erows:
            if len(r) == len(ehead) and all(finite_number(v) for v in r):
                v = dict(zip(ehead, map(float, r)))
                parts = v["damping"] + v["friction"] + v["fracture"] + v["topology"] + v["plastic"]
                if not c.expect(abs(parts - v["dissipated"]) <= 1e-9 * max(1.0, abs(v["dissipated"])),
                                f"energy.csv: step {r[0]}: damping + friction + fracture + topology + plastic "
                                f"= {parts} is not dissipated = {v['dissipated']}"):
                    break
    hhead, hrows = read_csv(c, os.path.join(out_dir, "history.csv"))
    if hhead:
        c.expect(hhead[:2] == ["step", "time"], "history.csv: header does not start with step,time")
        # step, time, 6 columns per probe, R.<group>.x/y, then (for a
        # model that forms cracks) fragments, cracks.
        tail = ["fragments", "cracks"] if hhead[-2:] == ["fragments", "cracks"] else []
        body = hhead[:len(hhead) - len(tail)]
        reactions = [h for h in body if h.startswith("R.")]
        probe_cols = body[2:len(body) - len(reactions)]
        c.expect(body[len(body) - len(reactions):] == reactions,
                 "history.csv: reaction columns are not after the probes")
        c.expect(len(probe_cols) % 6 == 0, "history.csv: not 6 columns per probe")
        if tail and hrows:
            # The fragment count never falls (bodies do not merge) and
            # agrees with run.json at the end.
            k = hhead.index("fragments")
            counts = [int(float(r[k])) for r in hrows]
            c.expect(all(b >= a for a, b in zip(counts, counts[1:])),
                     "history.csv: the fragment count falls")
            run_json = os.path.join(out_dir, "run.json")
            if os.path.exists(run_json):
                with open(run_json) as f:
                    frac = json.load(f).get("fracture", {})
                c.expect(frac.get("fragments") == counts[-1],
                         f"run.json: fracture.fragments = {frac.get('fragments')} is not the last "
                         f"history.csv count {counts[-1]}")
                c.expect(frac.get("min_jacobian", 0) > 0,
                         f"run.json: fracture.min_jacobian = {frac.get('min_jacobian')}: an element "
                         "is inverted")
        c.expect(len(reactions) % 2 == 0 and all(
            a.endswith(".x") and b.endswith(".y") and a[:-2] == b[:-2]
            for a, b in zip(reactions[::2], reactions[1::2])),
            f"history.csv: reaction columns {','.join(reactions)} are not R.<group>.x,R.<group>.y pairs")
        if probes is not None:
            want = [f"{p}.{q}" for p in probes for q in ("ux", "uy", "vx", "vy", "ax", "ay")]
            c.expect(probe_cols == want,
                     f"history.csv: probe columns {','.join(probe_cols)} are not {','.join(want)}")
    c.expect(len(erows) == len(hrows), f"energy.csv has {len(erows)} rows, history.csv {len(hrows)}")
    c.expect(run.get("history_rows") == len(erows),
             f"run.json: history_rows {run.get('history_rows')} but energy.csv has {len(erows)} rows")
    if erows and ehead and all(len(r) == len(ehead) for r in erows):
        ie = ehead.index("energy_error") if "energy_error" in ehead else 8
        errs = [float(r[ie]) for r in erows if finite_number(r[ie])]
        c.expect(all(e >= 0 for e in errs), "energy.csv: negative energy_error")
        last_step = int(float(erows[-1][0]))
        if status == "diverged" and isinstance(run.get("diverged_at_step"), int):
            c.expect(last_step < run["diverged_at_step"],
                     f"energy.csv: a row for step {last_step} at or after the divergence "
                     f"(step {run['diverged_at_step']})")
        if status == "completed":
            c.expect(abs(float(erows[-1][1]) - run.get("end_time", -1)) <= 1e-9 * max(1e-300, abs(run.get("end_time", 1))),
                     "energy.csv: the last row is not at run.json's end_time")

    frames, shapes = check_h5(c, os.path.join(out_dir, "results.h5"))
    c.expect(run.get("frames") == len(frames),
             f"run.json: frames {run.get('frames')} but results.h5 has {len(frames)}")
    check_xdmf(c, os.path.join(out_dir, "results.xdmf"), frames, shapes)
    if frames and erows:
        last_frame = max(s for _, s, _ in frames.values())
        if status == "interrupted":
            # The interrupted station gets a frame but not necessarily a row.
            c.expect(last_frame <= run.get("steps", 0),
                     f"results.h5 has a frame (step {last_frame}) after run.json's steps")
        else:
            c.expect(last_frame <= int(float(erows[-1][0])),
                     f"results.h5 has a frame (step {last_frame}) after the last energy.csv row")
    return c.failures


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir")
    ap.add_argument("--status", required=True, choices=["completed", "diverged", "interrupted"])
    ap.add_argument("--probes", help="comma-separated probe names expected in history.csv")
    a = ap.parse_args()
    failures = check(a.dir, a.status, a.probes.split(",") if a.probes else None)
    if failures:
        print(f"{a.dir}: {len(failures)} check(s) failed:", file=sys.stderr)
        for f in failures:
            print("  " + f, file=sys.stderr)
        return 1
    print(f"{a.dir}: complete {a.status} output")
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/python3
"""Check that an fdem output folder holds complete, consistent, finite files.

    check_outputs.py DIR --status completed|diverged|interrupted [--probes a,b] [--dim 2|3]
                     [--max-energy-error LIMIT [--energy-from STATION]]

Works for 2D (triangle) and 3D (tetrahedron, wedge, hexahedron, mixed)
outputs; the dimension is that of the geometry of /mesh/0 (its width, 2 or
3), or --dim, which then must agree. Checks (see docs/output.md):
  * results.xdmf, results.h5, history.csv, energy.csv, run.json exist and no
    *.part file is left;
  * run.json parses, has the documented keys and the expected status
    ("diverged" also needs diverged_at_step and message);
  * energy.csv has the documented header (15 columns, then one
    fracture.<interface> column per bonded interface), every row is finite,
    steps increase, and dissipated = damping + friction + fracture +
    topology + plastic + abrupt_release; history.csv has "step,time", then per probe 6
    (2D: NAME.ux,uy,vx,vy,ax,ay) or 9 (3D: NAME.ux,uy,uz,vx,vy,vz,ax,ay,az)
    columns, then R.<group>.x,.y pairs (2D) or .x,.y,.z triples (3D), and
    finite rows; with run.json's filter_cfc, a copy NAME.CFC<class> of every
    acceleration and reaction column after all the raw ones, in their order;
    both have run.json's history_rows rows;
  * results.h5 opens with h5py, every dataset is finite; every /mesh/<k> has
    a geometry [nodes][gdim], a part [cells] and either a uniform topology
    [cells][npc] (2D: triangles, npc 3; 3D: npc 4, 6 or 8) or a mixed one
    (a flat array of XDMF code + nodes per cell, with cell_type [cells] and
    offsets [cells + 1] that agree with it: codes 6, 8, 9 in 3D, 4 in 2D);
    node indices lie in range and the cells of the reference geometry are
    positively oriented (triangles counter-clockwise, wedges in VTK order);
    every /step/<i> has the attributes time, step, mesh and fields that fit
    its mesh (node vectors [nodes][3], zero z in 2D; cell tensors
    [cells][6]; cell scalars [cells]), frame steps strictly increase (no
    frame written twice); run.json's frames equals the number of /step
    groups, and nodes/elements those of the last frame's mesh;
  * results.xdmf is well-formed XML whose every DataItem names an existing
    dataset of results.h5 with the declared dimensions, one grid per frame,
    each with the topology type (Triangle, Tetrahedron, Wedge, Hexahedron or
    Mixed), element count and geometry type (XY, XYZ) of its mesh;
  * with --max-energy-error: the energy audit over the run, every row of
    energy.csv from station --energy-from (default 100) on and the last at
    most LIMIT, and run.json's final_energy_error and max_energy_error
    those of the rows.

Needs h5py and numpy: run it with /usr/bin/python3 (a pyenv python3 on PATH
may lack them). Exit 0 if all checks pass, 1 with the failures otherwise.
"""

import argparse
import csv
import json
import math
import os
import re
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np

ENERGY_HEADER = [
    "step", "time", "dt", "kinetic", "strain", "contact", "dissipated", "external_work",
    "energy_error", "damping", "friction", "fracture", "topology", "plastic", "abrupt_release",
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


# XDMF mixed-topology codes (XdmfTopologyType) and nodes per cell; fdem's
# mesh::CellType numbers of /mesh/<k>/cell_type; XDMF TopologyType names.
XDMF_CODE_NODES = {4: 3, 6: 4, 8: 6, 9: 8}
CELL_TYPE_CODE = {0: 4, 1: 6, 2: 8, 3: 9}
UNIFORM_TOPOLOGY = {(2, 3): "Triangle", (3, 4): "Tetrahedron", (3, 6): "Wedge",
                    (3, 8): "Hexahedron"}
CODES_OF_DIM = {2: {4}, 3: {6, 8, 9}}
NODE_VECTORS = ("displacement", "velocity")
CELL_TENSORS = ("stress", "strain", "plastic_strain_ply")
CELL_SCALARS = ("softening", "failed", "failure_mode", "fragment")


def signed_measure(x, code, nodes):
    """Signed area (2D triangle) or volume-like measure of a cell in results.h5's
    (VTK) node order: > 0 for a positively oriented cell."""
    p = x[nodes]
    if code == 4:
        return (p[1, 0] - p[0, 0]) * (p[2, 1] - p[0, 1]) - (p[2, 0] - p[0, 0]) * (p[1, 1] - p[0, 1])
    if code == 6:  # 0, 1, 2 counter-clockwise seen from 3
        return np.dot(np.cross(p[1] - p[0], p[2] - p[0]), p[3] - p[0])
    if code == 8:  # VTK wedge: 0, 1, 2 clockwise seen from 3, 4, 5
        b = (p[0] + p[1] + p[2]) / 3
        t = (p[3] + p[4] + p[5]) / 3
        return np.dot(np.cross(p[2] - p[0], p[1] - p[0]), t - b)
    # hexahedron: bottom 0-3 counter-clockwise seen from the top 4-7
    b = p[:4].mean(axis=0)
    t = p[4:].mean(axis=0)
    return np.dot(np.cross(p[2] - p[0], p[3] - p[1]), t - b)


def check_mesh(c, k, g):
    """Checks /mesh/<k>; returns (nodes, cells, gdim, XDMF topology name) or None."""
    for d in ("geometry", "topology", "part"):
        c.expect(d in g, f"results.h5: /mesh/{k}/{d} is missing")
    if not all(d in g for d in ("geometry", "topology", "part")):
        return None
    geo, top = g["geometry"][...], g["topology"][...]
    if not c.expect(geo.ndim == 2 and geo.shape[1] in (2, 3),
                    f"/mesh/{k}/geometry shape {geo.shape} is not [nodes][2] or [nodes][3]"):
        return None
    nn, gd = geo.shape
    c.expect(top.dtype.kind == "i", f"/mesh/{k}/topology is not an integer array")
    if top.ndim == 2:
        # One cell type: [cells][npc].
        nc, npc = top.shape
        name = UNIFORM_TOPOLOGY.get((gd, npc))
        if not c.expect(name is not None,
                        f"/mesh/{k}/topology shape {top.shape}: {npc} nodes per cell is no "
                        f"{gd}D cell type"):
            return None
        if gd == 2:
            c.expect(top.shape == (nc, 3), f"/mesh/{k}/topology shape")
        for d in ("cell_type", "offsets"):
            c.expect(d not in g, f"/mesh/{k}/{d} in a mesh of one cell type")
        code = {3: 4, 4: 6, 6: 8, 8: 9}[npc]
        cells = [(code, row) for row in top] if nc else []
        nodes_flat = top.reshape(-1)
    elif top.ndim == 1:
        # Mixed: per cell its XDMF code, then its nodes.
        name = "Mixed"
        for d in ("cell_type", "offsets"):
            c.expect(d in g, f"results.h5: /mesh/{k}/{d} is missing (mixed topology)")
        if not all(d in g for d in ("cell_type", "offsets")):
            return None
        ct, off = g["cell_type"][...], g["offsets"][...]
        nc = ct.shape[0]
        c.expect(ct.shape == (nc,), f"/mesh/{k}/cell_type shape {ct.shape}")
        if not c.expect(off.shape == (nc + 1,),
                        f"/mesh/{k}/offsets shape {off.shape}, not ({nc + 1},) for {nc} cells"):
            return None
        if not c.expect(off[0] == 0 and off[-1] == top.shape[0] and np.all(np.diff(off) > 0),
                        f"/mesh/{k}/offsets do not run from 0 to {top.shape[0]} (the topology "
                        "length), strictly increasing"):
            return None
        cells, nodes_flat, bad = [], [], []
        allowed = CODES_OF_DIM[gd]
        for i in range(nc):
            code = int(top[off[i]])
            n = off[i + 1] - off[i] - 1
            want = CELL_TYPE_CODE.get(int(ct[i]))
            if code not in allowed or want != code or XDMF_CODE_NODES[code] != n:
                bad.append(f"cell {i}: code {code}, cell_type {int(ct[i])}, {n} nodes")
                continue
            row = top[off[i] + 1: off[i + 1]]
            cells.append((code, row))
            nodes_flat.extend(row)
        c.expect(not bad, f"/mesh/{k}: mixed cells inconsistent with cell_type/offsets or not "
                          f"{gd}D (codes {sorted(allowed)}): {'; '.join(bad[:3])}")
        nodes_flat = np.asarray(nodes_flat, dtype=np.int64)
    else:
        c.expect(False, f"/mesh/{k}/topology has {top.ndim} dimensions")
        return None
    c.expect(g["part"].shape == (nc,), f"/mesh/{k}/part shape")
    if nc:
        in_range = c.expect(nodes_flat.min() >= 0 and nodes_flat.max() < nn,
                            f"/mesh/{k}/topology refers to nodes outside 0..{nn - 1}")
        if in_range:
            inverted = [i for i, (code, row) in enumerate(cells)
                        if not signed_measure(geo, code, row) > 0]
            c.expect(not inverted,
                     f"/mesh/{k}: {len(inverted)} cells inverted or degenerate in the stored node "
                     f"order (first: {inverted[:3]})")
    return nn, nc, gd, name


def check_h5(c, path, dim=None):
    """Returns {frame index: (time, step, mesh)}, the dataset shapes, the meshes
    {k: (nodes, cells, gdim, topology name)} and the dimension (None if unknown)."""
    shapes = {}
    frames = {}
    meshes = {}
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        c.expect(False, f"results.h5: cannot open: {e}")
        return frames, shapes, meshes, dim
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
            return frames, shapes, meshes, dim
        for k, g in f["mesh"].items():
            info = check_mesh(c, k, g)
            if info:
                meshes[int(k)] = info
        if 0 in meshes:
            gd = meshes[0][2]
            if dim is not None:
                c.expect(gd == dim, f"results.h5: /mesh/0/geometry is {gd}D, expected {dim}D")
            dim = gd
            c.expect(all(m[2] == gd for m in meshes.values()),
                     "results.h5: mesh versions of different dimensions")
        if not c.expect("step" in f, "results.h5: no /step group (no frame)"):
            return frames, shapes, meshes, dim
        for k, g in f["step"].items():
            ok = all(a in g.attrs for a in ("time", "step", "mesh"))
            if not c.expect(ok, f"results.h5: /step/{k} lacks time/step/mesh attributes"):
                continue
            t, s, m = float(g.attrs["time"]), int(g.attrs["step"]), int(g.attrs["mesh"])
            frames[int(k)] = (t, s, m)
            if not c.expect(m in meshes, f"/step/{k} refers to mesh {m}, which does not exist"):
                continue
            nn, nc, gd, _ = meshes[m]
            for field, ds in g.items():
                if field in NODE_VECTORS:
                    if c.expect(ds.shape == (nn, 3), f"/step/{k}/{field} shape {ds.shape}") and gd == 2:
                        c.expect(not ds[:, 2].any(), f"/step/{k}/{field}: 2D, but z is not 0")
                elif field in CELL_TENSORS:
                    c.expect(ds.shape == (nc, 6), f"/step/{k}/{field} shape {ds.shape}")
                elif field in CELL_SCALARS:
                    c.expect(ds.shape == (nc,), f"/step/{k}/{field} shape {ds.shape}")
                else:
                    c.expect(isinstance(ds, h5py.Dataset) and ds.shape[:1] in ((nn,), (nc,)),
                             f"/step/{k}/{field}: shape {getattr(ds, 'shape', None)} fits neither "
                             f"the {nn} nodes nor the {nc} cells of mesh {m}")
        idx = sorted(frames)
        c.expect(idx == list(range(len(idx))), f"results.h5: /step indices {idx} not 0..n-1")
        steps = [frames[i][1] for i in idx]
        dup = sorted({a for a, b in zip(steps, steps[1:]) if b <= a})
        c.expect(not dup, f"results.h5: frame steps not strictly increasing (step {dup[:3]} "
                          "written twice or out of order)")
        times = [frames[i][0] for i in idx]
        c.expect(all(a <= b for a, b in zip(times, times[1:])), "frame times decrease")
    return frames, shapes, meshes, dim


def check_xdmf(c, path, frames, shapes, meshes):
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
        # The grid's topology and geometry are those of its frame's mesh.
        if i not in frames or frames[i][2] not in meshes:
            continue
        k = frames[i][2]
        nn, nc, gd, name = meshes[k]
        top, geo = g.find("Topology"), g.find("Geometry")
        if c.expect(top is not None, f"results.xdmf: grid {i} has no Topology"):
            c.expect(top.get("TopologyType") == name,
                     f"results.xdmf: grid {i} TopologyType {top.get('TopologyType')}, mesh {k} "
                     f"is {name}")
            c.expect(top.get("NumberOfElements") == str(nc),
                     f"results.xdmf: grid {i} NumberOfElements {top.get('NumberOfElements')}, "
                     f"mesh {k} has {nc} cells")
            if name != "Mixed":
                npc = shapes.get(f"/mesh/{k}/topology", (0, 0))[-1]
                c.expect(top.get("NodesPerElement") == str(npc),
                         f"results.xdmf: grid {i} NodesPerElement {top.get('NodesPerElement')}, "
                         f"mesh {k} has {npc}")
            item = top.find("DataItem")
            c.expect(item is not None and (item.text or "").strip().endswith(f":/mesh/{k}/topology"),
                     f"results.xdmf: grid {i} topology is not /mesh/{k}/topology")
        if c.expect(geo is not None, f"results.xdmf: grid {i} has no Geometry"):
            want = "XYZ" if gd == 3 else "XY"
            c.expect(geo.get("GeometryType") == want,
                     f"results.xdmf: grid {i} GeometryType {geo.get('GeometryType')}, not {want}")
        if name == "Mixed":
            names = [a.get("Name") for a in g.findall("Attribute")]
            c.expect("cell_type" in names, f"results.xdmf: grid {i} (Mixed) has no cell_type")


def check_history_header(c, hhead, dim, probes, cfc=None):
    """Columns of history.csv: step, time, 3 dim per probe, dim per reaction
    group, then (for a model that forms cracks) fragments, cracks, then
    (with output.filter_cfc, run.json's filter_cfc = cfc) a copy
    NAME.CFC<class> of every probe acceleration and reaction column, in
    their order."""
    c.expect(hhead[:2] == ["step", "time"], "history.csv: header does not start with step,time")
    if dim is None:
        dim = 3 if any(h.endswith((".uz", ".z")) for h in hhead) else 2
    comps = "xyz"[:dim]
    suffix = f".CFC{cfc:g}" if cfc else None
    filtered = [h for h in hhead if suffix and h.endswith(suffix)]
    raw = hhead[:len(hhead) - len(filtered)]
    stray = [h for h in raw if re.search(r"[.]CFC[0-9.e+]+$", h)]
    c.expect(not stray, f"history.csv: filtered columns {','.join(stray)} "
                        + (f"among the raw ones or not of class {cfc:g}" if cfc else
                           "but run.json has no filter_cfc"))
    if cfc:
        want = [h + suffix for h in raw[2:]
                if h.startswith("R.") or h.rsplit(".", 1)[-1] in {"a" + d for d in comps}]
        c.expect(filtered == want, f"history.csv: filtered columns {','.join(filtered)} are not "
                                   f"{','.join(want)} (every acceleration and reaction, in order)")
    tail = ["fragments", "cracks"] if raw[-2:] == ["fragments", "cracks"] else []
    body = raw[:len(raw) - len(tail)]
    reactions = [h for h in body if h.startswith("R.")]
    probe_cols = body[2:len(body) - len(reactions)]
    c.expect(body[len(body) - len(reactions):] == reactions,
             "history.csv: reaction columns are not after the probes")
    per_probe = 3 * dim
    if c.expect(len(probe_cols) % per_probe == 0,
                f"history.csv: not {per_probe} columns per probe ({dim}D)"):
        suffixes = [q + d for q in "uva" for d in comps]
        for j in range(0, len(probe_cols), per_probe):
            block = probe_cols[j:j + per_probe]
            name = block[0].rsplit(".", 1)[0]
            want = [f"{name}.{q}" for q in suffixes]
            c.expect(block == want,
                     f"history.csv: probe columns {','.join(block)} are not {','.join(want)}")
    c.expect(len(reactions) % dim == 0 and all(
        all(h == f"{grp[0][:-2]}.{d}" for h, d in zip(grp, comps))
        for grp in (reactions[j:j + dim] for j in range(0, len(reactions), dim))),
        f"history.csv: reaction columns {','.join(reactions)} are not "
        + ",".join(f"R.<group>.{d}" for d in comps) + (" pairs" if dim == 2 else " triples"))
    if probes is not None:
        want = [f"{p}.{q}{d}" for p in probes for q in "uva" for d in comps]
        c.expect(probe_cols == want,
                 f"history.csv: probe columns {','.join(probe_cols)} are not {','.join(want)}")
    return tail


def check_energy_error(c, erows, ehead, run, limit, from_step):
    """The energy audit over the run: every row from station from_step on,
    and the last row, at most limit; run.json's max_energy_error and
    final_energy_error are those of the rows (6 significant digits)."""
    if not ehead or "energy_error" not in ehead:
        return
    k = ehead.index("energy_error")
    rows = [(int(float(r[0])), float(r[k])) for r in erows if len(r) == len(ehead)]
    if not rows:
        c.expect(False, "energy.csv: no rows for the energy audit")
        return
    judged = [e for s, e in rows if s >= from_step] + [rows[-1][1]]
    worst = max(judged)
    print(f"energy audit: largest energy_error {worst:.3e} over {len(judged)} rows from station "
          f"{from_step} and the last (limit {limit:g}); final {rows[-1][1]:.3e}")
    c.expect(worst <= limit, f"energy.csv: energy_error reaches {worst:.4g}, above the limit {limit:g} "
                             f"(rows from station {from_step} and the last)")
    fe = run.get("final_energy_error")
    if isinstance(fe, (int, float)) and fe >= 0:
        c.expect(abs(fe - rows[-1][1]) <= 1e-5 * max(abs(fe), 1e-30),
                 f"run.json: final_energy_error {fe} is not the last row's {rows[-1][1]}")
    me = run.get("max_energy_error")
    from_100 = [e for s, e in rows if s >= 100]
    if isinstance(me, (int, float)) and from_100:
        c.expect(me >= max(from_100) * (1 - 1e-5),
                 f"run.json: max_energy_error {me} is below the largest row from station 100, "
                 f"{max(from_100)}")


def check(out_dir, status, probes=None, dim=None, energy_limit=None, energy_from=100):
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
                parts = (v["damping"] + v["friction"] + v["fracture"] + v["topology"] + v["plastic"]
                         + v["abrupt_release"])
                if not c.expect(abs(parts - v["dissipated"]) <= 1e-9 * max(1.0, abs(v["dissipated"])),
                                f"energy.csv: step {r[0]}: damping + friction + fracture + topology + plastic "
                                f"+ abrupt_release "
                                f"= {parts} is not dissipated = {v['dissipated']}"):
                    break
    if energy_limit is not None:
        check_energy_error(c, erows, ehead, run, energy_limit, energy_from)
    # results.h5 first: its geometry tells the dimension of history.csv.
    frames, shapes, meshes, dim = check_h5(c, os.path.join(out_dir, "results.h5"), dim)
    hhead, hrows = read_csv(c, os.path.join(out_dir, "history.csv"))
    if hhead:
        cfc = run.get("filter_cfc")
        tail = check_history_header(c, hhead, dim, probes,
                                    cfc if isinstance(cfc, (int, float)) and cfc > 0 else None)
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

    c.expect(run.get("frames") == len(frames),
             f"run.json: frames {run.get('frames')} but results.h5 has {len(frames)}")
    if status == "completed" and frames and frames[max(frames)][2] in meshes:
        # The last frame is at the last station: its mesh is the final one.
        k = frames[max(frames)][2]
        nn, nc = meshes[k][:2]
        c.expect(run.get("nodes") == nn and run.get("elements") == nc,
                 f"run.json: nodes {run.get('nodes')}, elements {run.get('elements')}, but the "
                 f"last frame's mesh {k} has {nn} nodes, {nc} cells")
    check_xdmf(c, os.path.join(out_dir, "results.xdmf"), frames, shapes, meshes)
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
    ap.add_argument("--dim", type=int, choices=[2, 3],
                    help="expected dimension (default: that of /mesh/0/geometry)")
    ap.add_argument("--max-energy-error", type=float,
                    help="largest energy_error allowed in the rows from --energy-from on and the last")
    ap.add_argument("--energy-from", type=int, default=100,
                    help="first station of the energy audit (default 100: after the start-up "
                         "transient, as run.json's max_energy_error)")
    a = ap.parse_args()
    failures = check(a.dir, a.status, a.probes.split(",") if a.probes else None, a.dim,
                     a.max_energy_error, a.energy_from)
    if failures:
        print(f"{a.dir}: {len(failures)} check(s) failed:", file=sys.stderr)
        for f in failures:
            print("  " + f, file=sys.stderr)
        return 1
    print(f"{a.dir}: complete {a.status} output", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

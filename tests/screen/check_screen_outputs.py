#!/usr/bin/env python3
"""Check a fdem-screen output folder as a user's script would read it.

    check_screen_outputs.py DIR PLIES

- every file is there and no temporary folder is left;
- screen.xdmf parses and every HDF5 path it names exists in screen.h5,
  with the right number of values (h5py, as ParaView reads it);
- the cell fields (ply, indices, marker) have one value per cell, the
  marker is 0/1, and the marked cells of the HDF5 file agree with
  region.json's counts;
- region.json has PLIES plies and PLIES - 1 interfaces, its boxes hold its
  cells, and summary.txt and screen_history.csv are consistent with it.
"""
import csv
import json
import os
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np


def fail(msg):
    print("check_screen_outputs: " + msg)
    sys.exit(1)


def main():
    out, nplies = sys.argv[1], int(sys.argv[2])
    for f in ("screen.xdmf", "screen.h5", "region.json", "summary.txt", "screen_history.csv"):
        if not os.path.isfile(os.path.join(out, f)):
            fail(f"{f} missing in {out}")
    if os.path.exists(os.path.join(out, ".screen.part")):
        fail("the temporary folder .screen.part was left behind")
    tree = ET.parse(os.path.join(out, "screen.xdmf"))
    h5 = h5py.File(os.path.join(out, "screen.h5"), "r")
    fields = {}
    for item in tree.iter("DataItem"):
        if item.get("Format") != "HDF":
            continue
        fname, path = item.text.strip().split(":")
        if fname != "screen.h5":
            fail(f"the xdmf names {fname}, not screen.h5")
        if path not in h5:
            fail(f"{path} (named by the xdmf) is not in screen.h5")
        dims = [int(d) for d in item.get("Dimensions").split()]
        if list(h5[path].shape) != dims:
            fail(f"{path}: shape {h5[path].shape}, the xdmf says {dims}")
    for attr in tree.iter("Attribute"):
        item = attr.find("DataItem")
        path = item.text.strip().split(":")[1]
        fields.setdefault(attr.get("Name"), []).append(path)
    for name in ("displacement", "ply", "hoffman_index", "interlaminar_index", "von_mises_index", "plastic_strain", "marker", "seed"):
        if name not in fields:
            fail(f"field {name} is not in the xdmf")
    topo = next(tree.iter("Topology"))
    ncells = int(topo.get("NumberOfElements"))
    marker = np.asarray(h5[fields["marker"][-1]]).ravel()
    ply = np.asarray(h5[fields["ply"][-1]]).ravel()
    if marker.size != ncells or ply.size != ncells:
        fail(f"cell fields of {marker.size} values for {ncells} cells")
    if not np.all((marker == 0) | (marker == 1)):
        fail("the marker is not 0/1")
    if not np.all(np.isfinite(np.asarray(h5[fields["hoffman_index"][-1]]))):
        fail("non-finite Hoffman index")
    region = json.load(open(os.path.join(out, "region.json")))
    if region.get("format") != "fdem-screen region 1":
        fail("region.json: unknown format")
    if len(region["plies"]) != nplies or len(region["interfaces"]) != nplies - 1:
        fail(f"region.json: {len(region['plies'])} plies, {len(region['interfaces'])} interfaces")
    for j, p in enumerate(region["plies"]):
        n = int(np.sum(marker[ply == j]))
        if n != p["marked_cells"]:
            fail(f"ply {j}: {n} marked cells in screen.h5, region.json says {p['marked_cells']}")
        for x, y in p["cells"]:
            if not any(b["x0"] <= x <= b["x1"] and b["y0"] <= y <= b["y1"] for b in p["boxes"]):
                fail(f"ply {j}: cell ({x}, {y}) lies in none of its boxes")
    # The region as cell tags (a MeshTags grid "region": ply + 1 per marked cell).
    grid = next((g for g in tree.iter("Grid") if g.get("Name") == "region"), None)
    if grid is None and marker.sum() > 0:
        fail("no MeshTags grid 'region' in screen.xdmf although cells are marked")
    if grid is None:
        tags = np.zeros(0)
    else:
        tag_path = grid.find("Attribute").find("DataItem").text.strip().split(":")[1]
        tags = np.asarray(h5[tag_path]).ravel()
    if tags.size != int(marker.sum()):
        fail(f"region tags {tags.size} cells, the marker {int(marker.sum())}")
    for j, p in enumerate(region["plies"]):
        if int(np.sum(tags == j + 1)) != p["marked_cells"]:
            fail(f"region tags: ply {j} has {int(np.sum(tags == j + 1))} cells, region.json {p['marked_cells']}")
    frac = region["marked_volume_fraction"]
    if not 0 <= frac <= 1:
        fail(f"marked volume fraction {frac}")
    summary = open(os.path.join(out, "summary.txt")).read()
    if f"{100 * frac:.2f}% of the volume" not in summary:
        fail("summary.txt does not state the marked volume fraction of region.json")
    rows = list(csv.DictReader(open(os.path.join(out, "screen_history.csv"))))
    if not rows:
        fail("screen_history.csv has no steps")
    static = all(float(r["time"]) == 0 for r in rows)
    if static and abs(float(rows[-1]["load_factor"]) - 1.0) > 1e-12:
        fail("screen_history.csv does not end at the load envelope (factor 1)")
    print(f"check_screen_outputs: {out}: {ncells} cells, {int(marker.sum())} marked, "
          f"{len(fields['displacement'])} displacement steps: ok")


if __name__ == "__main__":
    main()

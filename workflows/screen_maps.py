#!/usr/bin/python3
"""Failure-index maps of a fdem-screen output folder.

    /usr/bin/python3 workflows/screen_maps.py OUT_DIR [--check]

Reads OUT_DIR/screen.xdmf (the HDF5 paths of the mesh and of each field at its
last time), screen.h5 and region.json (of `fdem-screen CASE --out OUT_DIR`),
and writes into OUT_DIR:

  screen_maps.png   plate: a row per ply, top ply first, in plan view (x, y).
                    Left the ply's Hoffman index (per in-plane column of cells
                    the largest over the ply's cells; one scale for all plies),
                    right the Chang-Springer index of the interface under it
                    (over the cells touching the interface from either side, as
                    the screen defines an interface's index). Outlined: marked
                    cells (black; an interface's: the ply-below cells of its
                    region) and cells >= threshold (white); dashed: the boxes
                    of region.json. Titles count plies from 1, as summary.txt.
                    beam: the section (x, z exaggerated) by the Hoffman index.
  screen_maps.json  per ply (0-based, as region.json) the peak index, its cell
                    centroid and the marked cells (marker of screen.h5); per
                    interface the peak interlaminar index and the marked cells
                    (as the screen: those of ply k touching it within margin +
                    cell_size / 2 of its seeds, the cells >= threshold).

The ply index is von Mises instead when region.json's measures have it and not
Hoffman (as the screen). --check: exit 1 with a one-line message unless every
ply's and interface's marked cells and peak index (relative 1e-9) agree with
region.json and the PNG is non-empty; else print one "screen_maps: ... ok".
"""
import json
import os
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import LineCollection, PolyCollection  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402
from matplotlib.tri import Triangulation  # noqa: E402

CMAP = "viridis"
LEGEND = [Line2D([], [], color="k", lw=1.6, label="marked cells (marker = 1)"),
          Line2D([], [], color="w", lw=1.6, label="cells at or above the threshold"),
          Line2D([], [], color="tab:red", lw=1.3, ls="--", label="region.json boxes")]


def fail(msg):
    sys.exit(f"screen_maps: {msg}")


def read_xdmf(path):
    """(topology type, topology path, geometry path, {field: HDF5 path at its last time})."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as e:
        fail(f"{path}: {e}")
    h5path = lambda e: e.find("DataItem").text.strip().split(":", 1)[1]  # noqa: E731
    topo, geom, last = root.find(".//Topology"), root.find(".//Geometry"), {}
    if topo is None or geom is None:
        fail(f"{path}: no mesh Topology/Geometry")
    for grid in root.iter("Grid"):
        t = float(grid.find("Time").get("Value")) if grid.find("Time") is not None else 0.0
        for a in grid.findall("Attribute"):
            if a.get("Name") not in last or t >= last[a.get("Name")][0]:
                last[a.get("Name")] = (t, h5path(a))
    return topo.get("TopologyType"), h5path(topo), h5path(geom), {k: v[1] for k, v in last.items()}


def load(out):
    """Cell type, geometry, topology, fields (cell fields flattened) and region.json of OUT_DIR."""
    kind, tpath, gpath, paths = read_xdmf(os.path.join(out, "screen.xdmf"))
    for n in ("ply", "hoffman_index", "von_mises_index", "interlaminar_index", "marker", "displacement"):
        if n not in paths:
            fail(f"{out}/screen.xdmf has no field {n}")
    with h5py.File(os.path.join(out, "screen.h5"), "r") as h5:
        X, T = np.asarray(h5[gpath], float), np.asarray(h5[tpath], np.int64)
        f = {n: np.asarray(h5[p], float) for n, p in paths.items()}
    f = {n: v if n == "displacement" else v.reshape(-1) for n, v in f.items()}
    with open(os.path.join(out, "region.json")) as fp:
        region = json.load(fp)
    if region.get("format") != "fdem-screen region 1":
        fail(f"{out}/region.json: unknown format {region.get('format')!r}")
    return kind, X, T, f, region


def within_reach(pts, seeds, reach):
    """Whether each point lies within in-plane distance `reach` of a seed (as region.cpp)."""
    inside = np.zeros(len(pts), bool)
    for a in range(0, len(pts) if len(seeds) else 0, 4096):   # chunks: bounded memory
        d = pts[a:a + 4096, None, :] - seeds[None, :, :]
        inside[a:a + 4096] = np.min(np.sum(d * d, axis=2), axis=1) <= reach * reach * (1 + 1e-12) + 1e-18
    return inside


def analyse(kind, X, T, f, region):
    """Per-cell geometry and fields, and per ply / interface the numbers of screen_maps.json."""
    beam, thr = region["structure"] == "beam", region["threshold"]
    V = X[T]                                              # (cells, nodes, gdim)
    c = V.mean(axis=1)
    zc = V[:, :, 1 if beam else 2]
    xy = np.column_stack([c[:, 0], np.zeros(len(c)) if beam else c[:, 1]])
    vm_only = "von_mises" in region.get("measures", []) and "hoffman" not in region["measures"]
    g = dict(kind=kind, beam=beam, X=X, T=T, V=V, xy=xy, ply=np.rint(f["ply"]).astype(int),
             marker=f["marker"] > 0.5, cs=f["interlaminar_index"], tol=1e-6 * max(region["extent"]),
             name="von Mises index" if vm_only else "Hoffman index",
             pidx=f["von_mises_index"] if vm_only else f["hoffman_index"], plies=[], interfaces=[])

    def part(d, cells, values, marked):
        i = cells[np.argmax(values[cells])] if len(cells) else None
        at = None if i is None else (c[i, 0], 0.0, c[i, 1]) if beam else c[i, :3]   # as region.json
        d.update(cells=cells, marked=marked, marked_cells=len(marked), peak_index=0.0 if i is None
                 else float(values[i]), peak_at=None if i is None else [float(v) for v in at])
        return d

    for p in region["plies"]:
        s = np.flatnonzero(g["ply"] == p["index"])
        g["plies"].append(part(dict(index=p["index"], angle=p["angle"], z=p["z"][1]), s, g["pidx"],
                               s[g["marker"][s]]))
    reach = region["margin"] + 0.5 * region["cell_size"]
    for q in region["interfaces"]:
        k, z = q["index"], q["z"]
        touch = (np.abs(zc.min(axis=1) - z) < g["tol"]) | (np.abs(zc.max(axis=1) - z) < g["tol"])
        seeds = xy[touch & (g["cs"] >= thr)]
        below = np.flatnonzero(touch & (g["ply"] == k) & g["marker"])
        marked = below[within_reach(xy[below], seeds, reach)]
        g["interfaces"].append(part(dict(index=k, between=[k, k + 1], z=z, seed_cells=len(seeds)),
                                    np.flatnonzero(touch), g["cs"], marked))
    return g


def footprints(g, cells, z):
    """Plan-view polygons tiling the columns of `cells`, and each cell's polygon (-1: none).
    Hexahedra: the x-y bounding rectangles of the columns (cells with one centroid x, y).
    Tetrahedra: the cells' triangular faces on the plane z (each cell: its face, else the
    face its centroid lies over)."""
    V, xy = g["V"][cells], g["xy"][cells]
    if g["kind"] != "Tetrahedron":
        lo, hi = V[:, :, :2].min(axis=1), V[:, :, :2].max(axis=1)
        _, col = np.unique(np.rint(xy / g["tol"]).astype(np.int64), axis=0, return_inverse=True)
        col = col.reshape(-1)
        clo, chi = np.full((col.max() + 1, 2), np.inf), np.full((col.max() + 1, 2), -np.inf)
        np.minimum.at(clo, col, lo), np.maximum.at(chi, col, hi)
        rect = [clo, np.column_stack([chi[:, 0], clo[:, 1]]), chi, np.column_stack([clo[:, 0], chi[:, 1]])]
        return np.stack(rect, axis=1), col
    on = np.abs(V[:, :, 2] - z) < g["tol"]
    own = on.sum(axis=1) == 3
    faces, owner = np.unique(np.sort(g["T"][cells[own]][on[own]].reshape(-1, 3), axis=1), axis=0,
                             return_inverse=True)
    ids, tri = np.unique(faces, return_inverse=True)
    tri = tri.reshape(-1, 3)
    which = Triangulation(g["X"][ids, 0], g["X"][ids, 1], tri).get_trifinder()(xy[:, 0], xy[:, 1])
    which[own] = owner.reshape(-1)
    return g["X"][ids][tri][:, :, :2], which


def boundary(polys):
    """The edges that only one of the polygons has: the outline of their union."""
    edges = {}
    for poly in polys:
        for a, b in zip(poly, np.roll(poly, -1, axis=0)):
            key = tuple(sorted((tuple(np.round(a, 6)), tuple(np.round(b, 6)))))
            if edges.pop(key, None) is None:
                edges[key] = (a, b)
    return list(edges.values())


def draw(ax, polys, values, marked, thr, norm):
    """Polygons coloured by value; the outlines of the marked ones and of those >= thr."""
    pc = PolyCollection(polys, cmap=CMAP, norm=norm, edgecolors="face", linewidths=0.4)
    pc.set_array(values)
    ax.add_collection(pc)
    for sel, colour, width in ((values >= thr, "w", 0.9), (marked, "k", 1.6)):
        ax.add_collection(LineCollection(boundary([polys[i] for i in np.flatnonzero(sel)]),
                                         colors=colour, linewidths=width, zorder=3))


def box(ax, x0, y0, x1, y1):
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ls="--", lw=1.3, ec="tab:red", zorder=4))


def plan_panel(ax, g, d, values, boxes, norm, thr, title):
    """Plan view of the part d (a ply or an interface): per column the largest value."""
    if len(d["cells"]):
        polys, which = footprints(g, d["cells"], d["z"])
        val, out, ok = np.full(len(polys), np.nan), np.zeros(len(polys), bool), which >= 0
        np.fmax.at(val, which[ok], values[d["cells"][ok]])
        out[which[ok & np.isin(d["cells"], d["marked"])]] = True
        draw(ax, polys, np.nan_to_num(val), out, thr, norm)
    for b in boxes:
        box(ax, b["x0"], b["y0"], b["x1"], b["y1"])
    ax.set_title(title, fontsize=9)
    ax.tick_params(labelsize=7)


def colourbar(fig, norm, axes, label, thr, shrink):
    cb = fig.colorbar(plt.cm.ScalarMappable(norm, CMAP), ax=axes, shrink=shrink, aspect=35)
    cb.set_label(f"{label} (black line: threshold {thr:g})", fontsize=8)
    cb.ax.axhline(thr, color="k", lw=1.5)
    cb.ax.tick_params(labelsize=7)


def plot_plate(g, region):
    """A row per ply, top ply first: the ply's index (left), the interface under it (right)."""
    n, (L, W, _), thr = len(g["plies"]), region["extent"], region["threshold"]
    fig, axes = plt.subplots(n, 2, figsize=(11, 0.8 + n * 4.6 * W / L), squeeze=False,
                             sharex=True, sharey=True, constrained_layout=True)
    pn = plt.Normalize(0, max([thr] + [p["peak_index"] for p in g["plies"]]))
    inorm = plt.Normalize(0, max([thr] + [q["peak_index"] for q in g["interfaces"]]))
    for row, p in enumerate(reversed(g["plies"])):
        plan_panel(axes[row, 0], g, p, g["pidx"], region["plies"][p["index"]]["boxes"], pn, thr,
                   f"ply {p['index'] + 1} ({p['angle']:g} deg): peak {p['peak_index']:.3g}, "
                   f"{p['marked_cells']} marked")
        axes[row, 0].set_ylabel("y (mm)", fontsize=8)
        if p["index"] > 0:
            q = g["interfaces"][p["index"] - 1]
            plan_panel(axes[row, 1], g, q, g["cs"], region["interfaces"][q["index"]]["boxes"], inorm, thr,
                       f"interface {q['index'] + 1}/{q['index'] + 2}: peak {q['peak_index']:.3g}, "
                       f"{q['marked_cells']} marked")
            continue
        axes[row, 1].set_axis_off()                     # no interface under the bottom ply
        axes[row, 1].legend(handles=LEGEND, loc="center", fontsize=8, facecolor="0.8", edgecolor="none",
                            title_fontsize=8, title=f"threshold {thr:g}, margin {region['margin']:g} mm:\n"
                            f"{int(g['marker'].sum())} of {len(g['ply'])} cells marked, "
                            f"{100 * region['marked_volume_fraction']:.2f}% of the volume")
    axes[0, 0].set_xlim(0, L), axes[0, 0].set_ylim(0, W)
    for ax in axes.ravel():
        ax.set_aspect("equal")
    for ax in axes[-1]:
        ax.set_xlabel("x (mm)", fontsize=8)
    colourbar(fig, pn, axes[:, 0], g["name"], thr, 0.6)
    colourbar(fig, inorm, axes[:, 1], "Chang-Springer index", thr, 0.6)
    fig.suptitle(f"fdem-screen: {g['name']} per ply (left), interlaminar index of the interface "
                 "under it (right); plan view, per column of cells the largest", fontsize=9)
    return fig


def plot_beam(g, region):
    """The section (x, z), z exaggerated, coloured by the ply index."""
    (L, _, H), thr = region["extent"], region["threshold"]
    stretch = max(1.0, L / (6 * H))                       # the section drawn about 6:1
    d = g["V"][:, :, :2] - g["V"][:, :, :2].mean(axis=1, keepdims=True)
    order = np.argsort(np.arctan2(d[:, :, 1], d[:, :, 0]), axis=1)   # convex cells: by angle
    fig, ax = plt.subplots(figsize=(11, 1.6 + 7.5 * stretch * H / L), constrained_layout=True)
    norm = plt.Normalize(0, max(thr, g["pidx"].max()))
    polys = np.take_along_axis(g["V"][:, :, :2], order[:, :, None], axis=1)
    draw(ax, polys, g["pidx"], g["marker"], thr, norm)
    for p in region["plies"]:
        ax.axhline(p["z"][1], color="0.7", lw=0.5)
        for b in p["boxes"]:
            box(ax, b["x0"], p["z"][0], b["x1"], p["z"][1])
    ax.set_xlim(0, L), ax.set_ylim(0, H), ax.set_aspect(stretch)
    ax.set_xlabel("x (mm)"), ax.set_ylabel("z (mm)")
    colourbar(fig, norm, ax, g["name"], thr, 1.0)
    ax.legend(handles=LEGEND, loc="upper center", bbox_to_anchor=(0.5, -0.3), ncol=3, fontsize=8,
              facecolor="0.8", edgecolor="none")
    ax.set_title(f"beam section: {g['name']} (z exaggerated x{stretch:.3g}); {int(g['marker'].sum())} of "
                 f"{len(g['ply'])} cells marked (threshold {thr:g}, margin {region['margin']:g} mm)",
                 fontsize=9)
    return fig


def write_atomic(path, write):
    """write(tmp) to a temporary file in path's folder, then rename it to path."""
    tmp = os.path.join(os.path.dirname(path), f".{os.path.basename(path)}.{os.getpid()}.part")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def dump(obj, path):
    with open(path, "w") as fp:
        fp.write(json.dumps(obj, indent=1) + "\n")


def main(argv):
    args = [a for a in argv if a != "--check"]
    if len(args) != 1 or args[0].startswith("-"):
        sys.exit("usage: " + __doc__.split("\n\n")[1].strip())
    out = args[0]
    kind, X, T, f, region = load(out)
    g = analyse(kind, X, T, f, region)
    fig = plot_beam(g, region) if g["beam"] else plot_plate(g, region)
    png = os.path.join(out, "screen_maps.png")
    write_atomic(png, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    plt.close(fig)
    keep = ("index", "angle", "between", "peak_index", "peak_at", "marked_cells", "seed_cells")
    summary = {"format": "screen_maps 1", "structure": region["structure"], "cell_type": kind,
               "ply_measure": g["name"], "threshold": region["threshold"],
               "max_displacement": float(np.linalg.norm(f["displacement"], axis=1).max()),
               "plies": [{k: p[k] for k in keep if k in p} for p in g["plies"]],
               "interfaces": [{k: q[k] for k in keep if k in q} for q in g["interfaces"]]}
    write_atomic(os.path.join(out, "screen_maps.json"), lambda tmp: dump(summary, tmp))
    if "--check" not in argv:
        return 0
    bad = [] if os.path.isfile(png) and os.path.getsize(png) > 0 else [f"{png} is missing or empty"]
    for what, one in (("plies", "ply"), ("interfaces", "interface")):   # g follows region.json's lists
        for m, r in zip(g[what], region[what]):
            close = abs(m["peak_index"] - r["peak_index"]) <= 1e-9 * abs(r["peak_index"])
            for key, same in (("marked_cells", m["marked_cells"] == r["marked_cells"]), ("peak_index", close)):
                if not same:
                    bad.append(f"{one} {m['index']}: {key} {m[key]!r} in screen.h5, "
                               f"region.json says {r[key]!r}")
    if bad:
        print(f"screen_maps: {out}: " + "; ".join(bad))
        return 1
    print(f"screen_maps: {out}: {len(g['plies'])} plies, {len(g['interfaces'])} interfaces, "
          f"{int(g['marker'].sum())} of {len(T)} cells marked; marked cells and peak indices agree "
          f"with region.json; {os.path.basename(png)} written: ok")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

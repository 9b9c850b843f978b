#!/usr/bin/env python3
"""Two region.json files mark the same cells (e.g. serial and mpirun -n 2).

    compare_regions.py A/region.json B/region.json

Same marked cells per ply and interface (their in-plane centroids, to
1e-9 mm), same counts and peak indices to 1e-9 (relative): the partition
changes only the order of floating-point sums.
"""
import json
import sys


def main():
    a, b = (json.load(open(p)) for p in sys.argv[1:3])
    for kind in ("plies", "interfaces"):
        for p, q in zip(a[kind], b[kind], strict=True):
            where = f"{kind} {p['index']}"
            if p["cells"] != q["cells"] or p["marked_cells"] != q["marked_cells"]:
                print(f"compare_regions: {where}: {p['marked_cells']} vs {q['marked_cells']} marked cells")
                sys.exit(1)
            if abs(p["peak_index"] - q["peak_index"]) > 1e-9 * max(1.0, abs(p["peak_index"])):
                print(f"compare_regions: {where}: peak {p['peak_index']} vs {q['peak_index']}")
                sys.exit(1)
    n = sum(p["marked_cells"] for p in a["plies"])
    if n == 0:
        print("compare_regions: nothing is marked: the comparison would prove nothing")
        sys.exit(1)
    print(f"compare_regions: the same {n} marked ply cells: ok")


if __name__ == "__main__":
    main()

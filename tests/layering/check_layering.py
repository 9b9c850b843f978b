#!/usr/bin/env python3
"""The library's layering, checked on its #include graph (issue 15).

- model/model.h, the input description, depends on no implementation: the
  headers it reaches (transitively) are descriptions only, the list ALLOWED.
  A new include there must be a description header added to the list.
- The 3D element set does not depend on the 2D one (solid3d.h does not reach
  tri3_plane_stress.h), nor the 2D on the 3D.

Exit code 1 with the include chain of every violation, 0 otherwise.
"""
import argparse
import os
import re
import sys

ALLOWED_FROM_MODEL = {
    "model/model.h", "model/time_function.h",
    "mesh/mesh.h", "mesh/crack_method.h",
    "element/section.h",
    "contact/contact_law.h", "contact/interface_spec.h", "contact/cohesive_law.h",
    "material/elastic_material.h",
    "io/toml_reader.h",
}
# (header, header it must not reach)
FORBIDDEN = [
    ("element/solid3d.h", "element/tri3_plane_stress.h"),
    ("element/tri3_plane_stress.h", "element/solid3d.h"),
]


def includes(root, header):
    path = os.path.join(root, header)
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return re.findall(r'^\s*#\s*include\s+"([^"]+)"', f.read(), re.M)


def closure(root, start):
    """Every project header reached from start, with the chain to it."""
    chain = {start: [start]}
    todo = [start]
    while todo:
        h = todo.pop()
        for i in includes(root, h):
            if i not in chain and os.path.exists(os.path.join(root, i)):
                chain[i] = chain[h] + [i]
                todo.append(i)
    return chain


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", required=True, help="the library's source folder (fdem/)")
    a = ap.parse_args()
    problems = []
    reached = closure(a.root, "model/model.h")
    if len(reached) < 3:
        problems.append(f"model/model.h reaches {len(reached)} headers: wrong --root?")
    for h, chain in sorted(reached.items()):
        if h not in ALLOWED_FROM_MODEL:
            problems.append("model/model.h reaches an implementation header: " + " -> ".join(chain))
    for start, bad in FORBIDDEN:
        c = closure(a.root, start)
        if len(c) < 2:
            problems.append(f"{start}: not found or includes nothing (wrong --root?)")
        if bad in c:
            problems.append(f"{start} reaches {bad}: " + " -> ".join(c[bad]))
    for p in problems:
        print("FAILED: " + p)
    if problems:
        return 1
    print(f"layering ok: model/model.h reaches {len(reached)} description headers")
    return 0


if __name__ == "__main__":
    sys.exit(main())

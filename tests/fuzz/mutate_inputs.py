#!/usr/bin/python3
"""Mutation fuzzer of fdem's input readers (model file, mesh, screen case).

Takes the bundled inputs (examples/beam_impact/beam.toml,
examples/plate_impact/plate.toml and case.toml, the quick models of
tests/data/cli/ and tests/data/screen/, their .geo files and .msh files
written from them), makes mutants of them and runs `fdem check` on each
(for a sample also a short `fdem run` with time.max_steps = 20), and
`fdem-screen check` on the case mutants (a sample also runs). Every run must
end cleanly:

- no death by a signal and no timeout;
- an exit code of the documented set (docs/cli.md): 0, 2, 3, 4, 5 for fdem;
  0, 1, 2, 5 for fdem-screen (1: Newton did not converge);
- a failure prints one line on stderr, and it starts with "error: " (after
  the model's warnings, one line each starting with "warning: ");
- a check that succeeds prints no "inf" or "nan" in its summary;
- a run that succeeds wrote energy.csv and history.csv without NaN or inf,
  and a run.json (fdem) or region.json (fdem-screen) that parses.

Mutations of TOML files (model and case): a number replaced by 0, -1,
1e308, -1e308, 1e-320, nan, inf, 4294967297 or 2^63, or by a string; a key
deleted or renamed; a string replaced; an array shortened, lengthened or
emptied; a table duplicated or deleted; two of these at once. Of meshes:
ASCII .msh (a number of a line changed: counts, tags, coordinates; a line
deleted or duplicated; the file truncated), binary .msh (bytes flipped, the
file truncated) and .geo (a number changed).

Deterministic: mutant i of base seed B has the seed B * 1000000 + i, and
everything about it (its kind, source and mutation) follows from that seed.
Each mutant is printed with its seed; `--only SEED` redoes one. The files of
failing mutants are kept under --work.

    /usr/bin/python3 tests/fuzz/mutate_inputs.py --fdem build/bin/fdem \\
        --screen build/bin/fdem-screen --source . --work /tmp/fuzz [--mutants 300]

The number of mutants is --mutants, else the environment variable
FDEM_FUZZ_MUTANTS, else 300 (the default suite, ctest -L fuzz); the base
seed --seed, else FDEM_FUZZ_SEED, else 1. A longer sweep: --mutants 5000
--seed 7 (or FDEM_FUZZ_MUTANTS=1000 ctest -L fuzz, within the test's
timeout). Exit code 0 if every mutant ended cleanly, 1 otherwise.
"""

import argparse
import collections
import concurrent.futures
import csv
import json
import math
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time

try:
    import resource
except ImportError:  # pragma: no cover
    resource = None

SPECIAL_NUMBERS = ["0", "-1", "1e308", "-1e308", "1e-320", "nan", "inf", "4294967297",
                   "9223372036854775808"]
FDEM_CODES = {0, 2, 3, 4, 5}
SCREEN_CODES = {0, 1, 2, 5}
# An fdem child may use at most this much address space: a mutant that asks
# for more ends in std::bad_alloc (exit code 5), not in the machine's OOM
# killer. (fdem-screen is not limited: MPI spins when an allocation fails.)
FDEM_ADDRESS_SPACE = 4 << 30

# --------------------------------------------------------------------------
# TOML text: a small lexer that finds keys, strings, numbers and arrays of a
# line without rewriting the file (the mutant keeps every other byte).

NUMBER_RE = re.compile(r"[+-]?(?:inf|nan|0x[0-9a-fA-F_]+|\d[\d_]*(?:\.\d[\d_]*)?(?:[eE][+-]?\d+)?)")
KEY_LINE_RE = re.compile(r"^(\s*)([A-Za-z0-9_.\"'-]+)(\s*=\s*)(.*)$")
HEADER_RE = re.compile(r"^\s*\[\[?\s*([^\]]+?)\s*\]\]?\s*(#.*)?$")


def value_tokens(line, start):
    """(kind, begin, end) of the strings, numbers and arrays of a value that
    starts at `start` (kind: 'string', 'number', 'array')."""
    out = []
    i, n = start, len(line)
    stack = []
    while i < n:
        c = line[i]
        if c == "#":
            break
        if c in "\"'":
            j = i + 1
            while j < n and line[j] != c:
                j += 2 if (line[j] == "\\" and c == '"') else 1
            out.append(("string", i, min(j + 1, n)))
            i = j + 1
            continue
        if c == "[":
            stack.append(i)
        elif c == "]" and stack:
            b = stack.pop()
            out.append(("array", b, i + 1))
        elif c == "{":
            pass
        else:
            m = NUMBER_RE.match(line, i)
            if m and (i == start or not (line[i - 1].isalnum() or line[i - 1] in "_.")):
                e = m.end()
                if e >= n or not (line[e].isalnum() or line[e] in "_."):
                    out.append(("number", i, e))
                    i = e
                    continue
        i += 1
    return out


class TomlText:
    def __init__(self, text):
        self.lines = text.splitlines(keepends=True)

    def text(self):
        return "".join(self.lines)

    def key_lines(self):
        """(line index, key, value start) of the `key = value` lines."""
        out = []
        for k, line in enumerate(self.lines):
            if line.lstrip().startswith("#"):
                continue
            m = KEY_LINE_RE.match(line.rstrip("\n"))
            if m:
                out.append((k, m.group(2), m.start(4)))
        return out

    def tokens(self, kind):
        out = []
        for k, key, start in self.key_lines():
            for t in value_tokens(self.lines[k], start):
                if t[0] == kind:
                    out.append((k, key, t[1], t[2]))
        return out

    def headers(self):
        return [k for k, line in enumerate(self.lines) if HEADER_RE.match(line)]

    def replace(self, k, b, e, new):
        line = self.lines[k]
        self.lines[k] = line[:b] + new + line[e:]


def mutate_toml(rng, text):
    """One TOML-aware mutation: (new text, kind, description) or None."""
    t = TomlText(text)
    kind = rng.choice(["number", "number", "number", "number_type", "key_delete", "key_rename",
                       "string", "array", "table_dup", "table_delete"])
    if kind in ("number", "number_type"):
        toks = t.tokens("number")
        if not toks:
            return None
        k, key, b, e = rng.choice(toks)
        old = t.lines[k][b:e]
        new = rng.choice(SPECIAL_NUMBERS) if kind == "number" else rng.choice(
            ['"x"', "true", "[1.0]", "{}"])
        t.replace(k, b, e, new)
        return t.text(), "toml:" + kind, f"{key}: {old} -> {new} (line {k + 1})"
    if kind == "key_delete":
        keys = t.key_lines()
        if not keys:
            return None
        k, key, _ = rng.choice(keys)
        del t.lines[k]
        return t.text(), "toml:key_delete", f"{key} deleted (line {k + 1})"
    if kind == "key_rename":
        keys = t.key_lines()
        if not keys:
            return None
        k, key, _ = rng.choice(keys)
        new = rng.choice([key + "s", key[:-1] if len(key) > 1 else key + "_", key.upper(),
                          "x_" + key])
        t.lines[k] = t.lines[k].replace(key, new, 1)
        return t.text(), "toml:key_rename", f"{key} -> {new} (line {k + 1})"
    if kind == "string":
        toks = t.tokens("string")
        if not toks:
            return None
        k, key, b, e = rng.choice(toks)
        old = t.lines[k][b:e]
        others = sorted({t.lines[kk][bb:ee] for kk, _, bb, ee in toks} - {old})
        choices = ['""', '"nonexistent"', '"' + "x" * 300 + '"', '"../"', '"all"',
                   '"rect.geo"', '"materials.toml"', old[:-1] + 'x' + old[-1]]
        if others:
            choices += [rng.choice(others)] * 3  # a valid name in the wrong place
        new = rng.choice(choices)
        t.replace(k, b, e, new)
        return t.text(), "toml:string", f"{key}: {old[:40]} -> {new[:40]} (line {k + 1})"
    if kind == "array":
        toks = t.tokens("array")
        if not toks:
            return None
        k, key, b, e = rng.choice(toks)
        old = t.lines[k][b:e]
        inner = old[1:-1].strip()
        items = [s.strip() for s in inner.split(",")] if inner and "[" not in inner else None
        op = rng.choice(["shorten", "lengthen", "empty"])
        if op == "empty" or not items:
            new = "[]"
        elif op == "shorten":
            new = "[" + ", ".join(items[:-1]) + "]"
        else:
            new = "[" + ", ".join(items + [items[-1]]) + "]"
        t.replace(k, b, e, new)
        return t.text(), "toml:array", f"{key}: {old[:40]} -> {new[:40]} ({op}, line {k + 1})"
    # Tables: the block from a header to the next.
    heads = t.headers()
    if not heads:
        return None
    h = rng.randrange(len(heads))
    b = heads[h]
    e = heads[h + 1] if h + 1 < len(heads) else len(t.lines)
    block = t.lines[b:e]
    name = t.lines[b].strip()
    if kind == "table_dup":
        t.lines[e:e] = block
        return t.text(), "toml:table_dup", f"{name} duplicated (line {b + 1})"
    del t.lines[b:e]
    return t.text(), "toml:table_delete", f"{name} deleted (line {b + 1})"


def mutate_toml_retry(rng, text, tries=20):
    for _ in range(tries):
        r = mutate_toml(rng, text)
        if r and r[0] != text:
            return r
    return None


# --------------------------------------------------------------------------
# Meshes


def mutate_msh_ascii(rng, data):
    lines = data.decode("latin-1").splitlines(keepends=True)
    op = rng.choice(["number", "number", "number", "delete", "duplicate", "truncate"])
    # Lines of the sections after $MeshFormat (counts, tags, coordinates).
    body = [k for k, l in enumerate(lines) if k > 2 and not l.startswith("$")]
    if not body:
        return None
    k = rng.choice(body)
    if op == "number":
        toks = list(re.finditer(r"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?", lines[k]))
        if not toks:
            return None
        m = rng.choice(toks)
        old = m.group(0)
        try:
            v = float(old)
        except ValueError:
            v = 0.0
        new = rng.choice(["0", "-1", str(int(v) + 1) if v.is_integer() else "1e308",
                          str(int(v) * 1000 + 7) if v.is_integer() else "nan", "2147483648",
                          "1e308", "99999999999"])
        lines[k] = lines[k][:m.start()] + new + lines[k][m.end():]
        desc = f"line {k + 1}: {old} -> {new}"
    elif op == "delete":
        desc = f"line {k + 1} deleted: {lines[k].strip()[:40]}"
        del lines[k]
    elif op == "duplicate":
        desc = f"line {k + 1} duplicated: {lines[k].strip()[:40]}"
        lines.insert(k, lines[k])
    else:
        desc = f"truncated after line {k}"
        lines = lines[:k]
    return "".join(lines).encode("latin-1"), "mesh:msh_ascii", f"{op}: {desc}"


def mutate_msh_binary(rng, data):
    # Leave the $MeshFormat header (its first ~40 bytes) alone most of the time.
    start = data.find(b"$EndMeshFormat")
    start = start + 14 if start > 0 and rng.random() < 0.9 else 0
    if start >= len(data):
        return None
    b = bytearray(data)
    if rng.random() < 0.15:
        cut = rng.randrange(start, len(b))
        return bytes(b[:cut]), "mesh:msh_binary", f"truncated at byte {cut} of {len(b)}"
    flips = []
    for _ in range(rng.randint(1, 8)):
        pos = rng.randrange(start, len(b))
        old = b[pos]
        b[pos] = rng.choice([0x00, 0xFF, 0x7F, 0x80, old ^ (1 << rng.randrange(8))])
        flips.append(f"{pos}:{old:02x}->{b[pos]:02x}")
    return bytes(b), "mesh:msh_binary", "bytes " + " ".join(flips)


def is_binary_msh(data):
    """Whether a .msh file is binary: "$MeshFormat\n4.1 1 8" (ASCII: "4.1 0 8")."""
    lines = data[:100].split(b"\n")
    return len(lines) > 1 and lines[1].split()[1:2] == [b"1"]


def mutate_geo(rng, data):
    text = data.decode("latin-1")
    lines = text.splitlines(keepends=True)
    cand = []
    for k, line in enumerate(lines):
        code = line.split("//")[0]
        for m in re.finditer(r"(?<![\w.])[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?(?![\w.])", code):
            cand.append((k, m.start(), m.end()))
    if not cand:
        return None
    k, b, e = rng.choice(cand)
    old = lines[k][b:e]
    new = rng.choice(SPECIAL_NUMBERS + ["2", "1e-3", "1e6"])
    lines[k] = lines[k][:b] + new + lines[k][e:]
    return "".join(lines).encode("latin-1"), "mesh:geo", f"line {k + 1}: {old} -> {new}"


# --------------------------------------------------------------------------
# Seeds


class Seed:
    def __init__(self, name, model, files, program="fdem", weight=1.0, mesh=None):
        self.name = name        # label
        self.model = model      # path of the TOML file (model or case)
        self.files = files      # other files the model needs: {name in the folder: path}
        self.program = program  # fdem | screen
        self.weight = weight
        self.mesh = mesh        # name (in files) of the mesh to mutate, for mesh seeds


def toml_refs(path):
    """The files a model names (mesh, material_library), relative to its folder."""
    import tomllib
    with open(path, "rb") as f:
        d = tomllib.load(f)
    return [d[k] for k in ("mesh", "material_library") if isinstance(d.get(k), str)]


def write_msh_files(src, work):
    """.msh files written by the gmsh program from rect.geo and
    solid3d_plate.geo (ASCII 4.1 and 2.2, binary 4.1), with a model for each;
    [] without gmsh."""
    gmsh = shutil.which("gmsh")
    if not gmsh:
        print("note: no gmsh program: no .msh mutants except tangled.msh")
        return []
    d = os.path.join(work, "msh_seeds")
    os.makedirs(d, exist_ok=True)
    out = []
    cli = os.path.join(src, "tests", "data", "cli")
    for geo, dim, model in (("rect.geo", 2, "good.toml"), ("solid3d_plate.geo", 3,
                                                           "solid3d_plate.toml")):
        for tag, fmt, binary in (("v41", "msh41", False), ("v22", "msh22", False),
                                 ("bin", "msh41", True)):
            if dim == 3 and tag == "v22":
                continue
            name = f"{os.path.splitext(geo)[0]}_{tag}.msh"
            cmd = [gmsh, os.path.join(cli, geo), f"-{dim}", "-format", fmt, "-o",
                   os.path.join(d, name)] + (["-bin"] if binary else [])
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            text = open(os.path.join(cli, model)).read().replace(f'"{geo}"', f'"{name}"')
            mp = os.path.join(d, f"{os.path.splitext(model)[0]}_{tag}.toml")
            with open(mp, "w") as f:
                f.write(text)
            out.append((mp, name, os.path.join(d, name), binary))
    return out


def make_seeds(src, work, with_screen):
    cli = os.path.join(src, "tests", "data", "cli")
    seeds = []

    def model_seed(path, weight=1.0, name=None):
        folder = os.path.dirname(path)
        files = {r: os.path.join(folder, r) for r in toml_refs(path)}
        seeds.append(Seed(name or os.path.relpath(path, src), path, files, "fdem", weight))
        return seeds[-1]

    for m in ("good.toml", "interface_ok.toml", "failure_ok.toml", "solid3d_plate.toml",
              "solid3d_block.toml", "solid3d_interface.toml"):
        model_seed(os.path.join(cli, m))
    model_seed(os.path.join(src, "examples", "beam_impact", "beam.toml"))
    model_seed(os.path.join(src, "examples", "plate_impact", "plate.toml"), weight=0.25)
    model_seeds = list(seeds)
    # Mesh seeds: a model and the mesh file of it to mutate.
    mesh_seeds = []
    for s in model_seeds[:6] + model_seeds[6:7]:
        for f in s.files:
            if f.endswith(".geo"):
                mesh_seeds.append(Seed(s.name + ":" + f, s.model, s.files, "fdem", 1.0, f))
    tangled = os.path.join(cli, "tangled.toml")
    mesh_seeds.append(Seed("tangled.msh", tangled, {"tangled.msh": os.path.join(cli, "tangled.msh")},
                           "fdem", 1.0, "tangled.msh"))
    msh_seeds = []
    for mp, name, path, binary in write_msh_files(src, work):
        model_seed(mp, name=os.path.relpath(mp, work))
        msh_seeds.append(Seed(name, mp, {name: path}, "fdem", 1.0, name))
    case_seeds = []
    if with_screen:
        for c in (os.path.join(src, "examples", "plate_impact", "case.toml"),
                  os.path.join(src, "tests", "data", "screen", "clamped_plate.toml"),
                  os.path.join(src, "tests", "data", "screen", "newmark_bar.toml")):
            case_seeds.append(Seed(os.path.relpath(c, src), c, {}, "screen"))
    return seeds, mesh_seeds, msh_seeds, case_seeds


# --------------------------------------------------------------------------
# Running


class Result:
    def __init__(self, mutant):
        self.mutant = mutant
        self.steps = []     # (what, exit code or 'timeout'/'signal N')
        self.problems = []  # what was wrong
        self.message = ""   # the (first) error message of a failing step

    @property
    def code(self):
        return self.steps[0][1] if self.steps else None


ADDRESS_SPACE = [FDEM_ADDRESS_SPACE]


def limit_memory():
    os.setsid()
    if resource is not None and ADDRESS_SPACE[0] > 0:
        try:
            resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE[0], ADDRESS_SPACE[0]))
        except (ValueError, OSError):
            pass


def run_command(cmd, cwd, timeout, env, limit):
    t0 = time.monotonic()
    p = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
                         preexec_fn=limit_memory if limit else os.setsid)
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        out, err = p.communicate()
        return "timeout", out.decode(errors="replace"), err.decode(errors="replace"), \
            time.monotonic() - t0
    return p.returncode, out.decode(errors="replace"), err.decode(errors="replace"), \
        time.monotonic() - t0


def error_lines_ok(err):
    # The model's warnings (one line each, "warning: ...") may come first.
    lines = [l for l in err.splitlines() if l.strip() and not l.startswith("warning: ")]
    if len(lines) != 1:
        return f"stderr has {len(lines)} lines, not one: " + " | ".join(l[:100] for l in lines[:4])
    if not lines[0].startswith("error: "):
        return "stderr does not start with 'error: ': " + lines[0][:160]
    return ""


NONFINITE_RE = re.compile(r"(?<![A-Za-z])(inf|nan|-nan)(?![A-Za-z])", re.I)


def csv_nonfinite(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    for r, row in enumerate(rows[1:], start=2):
        for c, v in enumerate(row):
            try:
                x = float(v)
            except ValueError:
                continue
            if not math.isfinite(x):
                return f"{os.path.basename(path)} row {r} column {rows[0][c] if c < len(rows[0]) else c} = {v}"
    return ""


def json_problem(path):
    def bad(c):
        raise ValueError(f"non-finite number {c}")
    try:
        with open(path) as f:
            json.load(f, parse_constant=bad)
    except (ValueError, OSError) as e:
        return f"{os.path.basename(path)} does not parse: {e}"
    return ""


def check_outputs(out_dir, files, jsons):
    probs = []
    for f in files:
        p = os.path.join(out_dir, f)
        if not os.path.exists(p):
            probs.append(f"{f} missing")
            continue
        why = csv_nonfinite(p)
        if why:
            probs.append("non-finite value in " + why)
    for j in jsons:
        p = os.path.join(out_dir, j)
        if not os.path.exists(p):
            probs.append(f"{j} missing")
        else:
            why = json_problem(p)
            if why:
                probs.append(why)
    return probs


def judge(res, what, rc, out, err, codes):
    res.steps.append((what, rc))
    if rc != 0:
        lines = [l for l in err.splitlines() if l.startswith("error: ")] or err.splitlines()[-1:]
        res.message = lines[0][:160] if lines else ""
    if rc == "timeout":
        res.problems.append(f"{what}: timeout")
        return False
    if rc < 0:
        res.problems.append(f"{what}: killed by signal {-rc} ({signal.Signals(-rc).name})")
        return False
    if rc not in codes:
        res.problems.append(f"{what}: exit code {rc} not in {sorted(codes)}: {err.strip()[-300:]}")
        return False
    if rc != 0 and rc != 4:
        why = error_lines_ok(err)
        if why:
            res.problems.append(f"{what}: exit {rc}: {why}")
    return True


def run_mutant(m, args):
    res = Result(m)
    env = dict(os.environ)
    env.setdefault("OMP_NUM_THREADS", "1")
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    env.update({"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
                "OMPI_MCA_rmaps_base_oversubscribe": "1"})
    model = os.path.join(m.dir, os.path.basename(m.seed.model))
    if m.seed.program == "fdem":
        rc, out, err, dt = run_command([args.fdem, "check", model], m.dir, args.timeout, env, True)
        m.time += dt
        if judge(res, "check", rc, out, err, FDEM_CODES) and rc == 0:
            summary = "\n".join(err.splitlines()[1:])
            if NONFINITE_RE.search(summary):
                res.problems.append("check: exit 0 but its summary has inf/nan: " +
                                    " ".join(summary.split())[:200])
            if m.run:
                text = open(model).read()
                text2 = re.sub(r"(?m)^\[time\][ \t]*(#.*)?$", "[time]\nmax_steps = 20", text, count=1)
                if text2 != text:
                    rm = os.path.join(m.dir, "run_" + os.path.basename(model))
                    with open(rm, "w") as f:
                        f.write(text2)
                    od = os.path.join(m.dir, "out")
                    rc, out, err, dt = run_command(
                        [args.fdem, "run", rm, "--out", od, "--quiet", "--threads", "1"], m.dir,
                        args.run_timeout, env, True)
                    m.time += dt
                    if judge(res, "run", rc, out, err, FDEM_CODES) and rc == 0:
                        for p in check_outputs(od, ["energy.csv", "history.csv"], ["run.json"]):
                            res.problems.append("run: exit 0 but " + p)
    else:
        rc, out, err, dt = run_command([args.screen, "check", model], m.dir, args.timeout, env,
                                       False)
        m.time += dt
        if judge(res, "screen check", rc, out, err, SCREEN_CODES) and rc == 0:
            if NONFINITE_RE.search(out.split(":", 1)[-1]):
                res.problems.append("screen check: exit 0 but it prints inf/nan: " + out[:200])
            if m.run:
                od = os.path.join(m.dir, "out")
                rc, out, err, dt = run_command([args.screen, model, "--out", od, "--quiet"], m.dir,
                                               args.run_timeout, env, False)
                m.time += dt
                if judge(res, "screen run", rc, out, err, SCREEN_CODES) and rc == 0:
                    for p in check_outputs(od, ["screen_history.csv"], ["region.json"]):
                        res.problems.append("screen run: exit 0 but " + p)
                    if NONFINITE_RE.search(out.split("index", 1)[-1]):
                        res.problems.append("screen run: its summary has inf/nan: " + out[:200])
    return res


# --------------------------------------------------------------------------
# Mutants


class Mutant:
    def __init__(self, index, seed_value):
        self.index = index
        self.seed_value = seed_value
        self.kind = ""
        self.desc = ""
        self.seed = None
        self.run = False
        self.dir = ""
        self.time = 0.0


def weighted(rng, seeds):
    return rng.choices(seeds, weights=[s.weight for s in seeds])[0]


def make_mutant(i, base, seeds, args):
    """Mutant i: its kind, source and files, all from its seed."""
    sv = base * 1000000 + i
    rng = random.Random(sv)
    models, meshes, mshs, cases = seeds
    m = Mutant(i, sv)
    m.dir = os.path.join(args.work, f"m{sv}")
    geos = [s for s in meshes if s.mesh.endswith(".geo")]
    kinds = [("model", 0.50, models), ("double", 0.05, models), ("geo", 0.07, geos),
             ("msh", 0.13, mshs + [s for s in meshes if s.mesh.endswith(".msh")]),
             ("case", 0.15 if cases else 0.0, cases)]
    kinds = [k for k in kinds if k[2] and k[1] > 0]
    group, _, pool = rng.choices(kinds, weights=[k[1] for k in kinds])[0]
    for _ in range(50):
        seed = weighted(rng, pool)
        files = {os.path.basename(seed.model): open(seed.model, "rb").read()}
        for name, path in seed.files.items():
            files[name] = open(path, "rb").read()
        r = None
        if group in ("model", "case", "double"):
            text = files[os.path.basename(seed.model)].decode()
            r = mutate_toml_retry(rng, text)
            if r and group == "double":
                r2 = mutate_toml_retry(rng, r[0])
                if r2:
                    r = (r2[0], "toml:double", r[2] + "; " + r2[2])
            if r:
                files[os.path.basename(seed.model)] = r[0].encode()
        else:
            data = files[seed.mesh]
            if seed.mesh.endswith(".geo"):
                r = mutate_geo(rng, data)
            elif is_binary_msh(data):
                r = mutate_msh_binary(rng, data)
            else:
                r = mutate_msh_ascii(rng, data)
            if r:
                files[seed.mesh] = r[0]
        if r:
            break
    else:
        raise RuntimeError(f"mutant {sv}: no mutation found")
    m.seed = seed
    m.kind = ("case:" if seed.program == "screen" else "") + r[1]
    m.desc = f"{seed.name}: {r[2]}"
    p_run = args.screen_run_fraction if seed.program == "screen" else args.run_fraction
    m.run = rng.random() < p_run
    m.files = files
    return m


def write_mutant(m):
    if os.path.isdir(m.dir):
        shutil.rmtree(m.dir)
    os.makedirs(m.dir)
    for name, data in m.files.items():
        with open(os.path.join(m.dir, name), "wb") as f:
            f.write(data)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fdem", required=True)
    ap.add_argument("--screen", default="", help="fdem-screen (case mutants only with it)")
    ap.add_argument("--source", required=True, help="the repository's top folder")
    ap.add_argument("--work", required=True, help="folder of the mutants (failing ones are kept)")
    ap.add_argument("--mutants", type=int,
                    default=int(os.environ.get("FDEM_FUZZ_MUTANTS", "300")))
    ap.add_argument("--seed", type=int, default=int(os.environ.get("FDEM_FUZZ_SEED", "1")),
                    help="base seed (mutant i has the seed SEED * 1000000 + i)")
    ap.add_argument("--only", type=int, action="append", default=[],
                    help="redo the mutant of this seed only (repeatable)")
    ap.add_argument("--jobs", "-j", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=60.0, help="per check, seconds")
    ap.add_argument("--run-timeout", type=float, default=120.0, help="per run, seconds")
    ap.add_argument("--run-fraction", type=float, default=0.5,
                    help="share of model mutants that also run (20 steps) if they check")
    ap.add_argument("--screen-run-fraction", type=float, default=0.04,
                    help="share of case mutants that also run if they check")
    ap.add_argument("--address-space", type=float, default=FDEM_ADDRESS_SPACE / 2**30,
                    help="GB of address space an fdem child may use (0: no limit, e.g. for a "
                         "build with AddressSanitizer)")
    ap.add_argument("--keep", action="store_true", help="keep the files of every mutant")
    ap.add_argument("--quiet", action="store_true", help="print failures and the summary only")
    args = ap.parse_args()
    args.work = os.path.abspath(args.work)
    ADDRESS_SPACE[0] = int(args.address_space * 2**30)
    args.fdem = os.path.abspath(args.fdem)
    if args.screen:
        args.screen = os.path.abspath(args.screen)
    os.makedirs(args.work, exist_ok=True)
    if not args.only:  # the mutants of an earlier sweep
        for d in os.listdir(args.work):
            if re.fullmatch(r"m\d+|seed_.*", d):
                shutil.rmtree(os.path.join(args.work, d), ignore_errors=True)
    with_screen = bool(args.screen) and os.path.exists(args.screen)
    if args.screen and not with_screen:
        print(f"note: {args.screen} not found: no case mutants")
    seeds = make_seeds(os.path.abspath(args.source), args.work, with_screen)

    t0 = time.monotonic()
    failures = []
    results = []
    # The unmodified seeds first: they must check.
    plan = []
    if not args.only:
        for s in seeds[0] + seeds[3]:
            m = Mutant(-1, 0)
            m.seed, m.kind, m.desc = s, ("case:" if s.program == "screen" else "") + "seed", s.name
            m.dir = os.path.join(args.work, "seed_" + re.sub(r"[^\w.]+", "_", s.name))
            m.files = {os.path.basename(s.model): open(s.model, "rb").read()}
            m.files.update({n: open(p, "rb").read() for n, p in s.files.items()})
            plan.append(m)
        indices = range(args.mutants)
    else:
        indices = []
        for sv in args.only:
            if sv // 1000000 != args.seed:
                args.seed = sv // 1000000
            indices.append(sv % 1000000)
    for i in indices:
        plan.append(make_mutant(i, args.seed, seeds, args))

    def work(m):
        write_mutant(m)
        r = run_mutant(m, args)
        if not r.problems and not args.keep:
            shutil.rmtree(m.dir, ignore_errors=True)
        return r

    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as ex:
        for r in ex.map(work, plan):
            results.append(r)
            m = r.mutant
            steps = ", ".join(f"{w} {c}" for w, c in r.steps)
            line = f"{'FAIL' if r.problems else 'ok  '} seed {m.seed_value} {m.kind}: {m.desc} -> {steps}"
            if r.message:
                line += f" ({r.message})"
            if r.problems:
                failures.append(r)
                print(line + "\n      " + "\n      ".join(r.problems) + f"\n      files: {m.dir}")
            elif not args.quiet:
                print(line)
            sys.stdout.flush()
    wall = time.monotonic() - t0

    # Summary: mutants per kind and their exit codes.
    table = collections.OrderedDict()
    for r in sorted(results, key=lambda r: (r.mutant.index >= 0, r.mutant.kind)):
        k = r.mutant.kind
        row = table.setdefault(k, collections.Counter())
        row["mutants"] += 1
        row[f"check {r.code}"] += 1
        for what, c in r.steps[1:]:
            row[f"run {c}"] += 1
        if r.problems:
            row["failed"] += 1
    cols = sorted({c for row in table.values() for c in row if c not in ("mutants", "failed")},
                  key=lambda c: (c.split()[0], str(c.split()[1]).zfill(8)))
    head = ["kind", "mutants"] + cols + ["failed"]
    width = max(len(k) for k in table) if table else 4
    print()
    print(f"{'kind':<{width}}  " + "  ".join(f"{c:>9}" for c in head[1:]))
    total = collections.Counter()
    for k, row in table.items():
        total.update(row)
        print(f"{k:<{width}}  " + "  ".join(f"{row.get(c, 0):>9}" for c in head[1:]))
    print(f"{'total':<{width}}  " + "  ".join(f"{total.get(c, 0):>9}" for c in head[1:]))
    n_mut = sum(1 for r in results if r.mutant.index >= 0)
    runs = sum(len(r.steps) - 1 for r in results)
    cpu = resource.getrusage(resource.RUSAGE_CHILDREN) if resource else None
    cpu = f", {cpu.ru_utime + cpu.ru_stime:.0f} s CPU" if cpu else ""
    print(f"\n{n_mut} mutants (+{len(results) - n_mut} seeds), {runs} runs, base seed {args.seed}: "
          f"{wall:.1f} s on {args.jobs} jobs{cpu}; {len(failures)} failed")
    if failures:
        print("failing seeds (redo one with --only SEED): " +
              " ".join(str(r.mutant.seed_value) for r in failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

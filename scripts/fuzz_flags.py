#!/usr/bin/python3
"""Fuzz harness over the flags of the tools (issue 11, item 7; docs/reliability.md, "Fuzz").

Each case gives a tool one to four flags with random values: valid ones, boundary values (0,
negative, 1e-300, 1e300, nan, inf, the largest integers and one past them), malformed ones (text,
empty, wrong list lengths, a missing value) and unknown or repeated flags. A case passes when the
tool, within --timeout seconds,
  * exits 0 and every number it wrote (stdout, and every CSV of triplet_packing's folder) is
    finite, apart from the documented "no data" entries (docs/outputs.md: G6 of an empty shell,
    the relaxation time of a run that never relaxed, standard errors of one realization, z and
    the zeta means and maxima of a bed one cell thin, whose virtual box holds no centre), or
  * exits 2 (bad input) or 3 (beyond the model or an unsafe step) with one message: a first line
    "TOOL: ..." (at most one more line, the pointer to --help), no NaN in it, no crash report.
Some cases read flags from a --config file written for them (a few valid `flag = value` lines
from the tool's table), and most of those files hold one fault (a repeated key, an unclosed list,
a [section], `==`, an unclosed quote, a line without `=`): such a case passes only with exit 2 and
`TOOL: --config FILE:LINE:` naming the faulty line. Some collision cases give --trace a target
that is not a regular file (a symbolic link, a FIFO with a reader, a character device made with
mknod, all in the case's folder): the target must still be what it was after the run (the link a
link, the FIFO a FIFO, the device a device). Some triplet_packing cases give --out a regular file
or a FIFO (never run into: refused, naming it as no folder), a symbolic link to a folder (used
through it, the link kept) or a folder whose lock the harness holds, as a run in progress would
(never run into, nothing written there).
Anything else fails: another exit code, a signal, a sanitizer report, a hang, NaN where a number
belongs. The base flags keep valid runs short (a few triplets, microseconds of simulated time,
--max-steps 2e5), so a run past the time bound is a hang, not a long run.

usage: scripts/fuzz_flags.py [--build DIR] [--cases N] [--seed S] [--jobs J] [--timeout S]
"""
import argparse
import concurrent.futures
import csv
import fcntl
import math
import os
import random
import re
import shutil
import subprocess
import stat
import sys
import tempfile
import threading
import time

BIG = ["9223372036854775807", "9223372036854775808", "18446744073709551616", "-9223372036854775809",
       "99999999999999999999999"]
EDGE = ["0", "-1", "-0", "1e-300", "1e300", "nan", "-nan", "inf", "-inf", "", "abc", "1e", "0x10", "1,2",
        " 1", "1 ", "4.9e-324", "1.7976931348623157e308"] + BIG


def num(lo, hi, log=False):
    def gen(r):
        if log:
            return f"{math.exp(r.uniform(math.log(lo), math.log(hi))):.6g}"
        return f"{r.uniform(lo, hi):.6g}"
    return gen


def integer(lo, hi):
    return lambda r: str(r.randint(lo, hi))


def vec(n, g):
    return lambda r: ",".join(g(r) for _ in range(n))


def const(v):
    return lambda r: v


# flag: (generator of a valid value or None for a switch, extra bad values)
TRIPLET = {
    "--cells": (vec(3, integer(1, 5)), ["0,1,1", "1,1", "1,1,1,1", "-1,2,2", "1000,1000,1000", "2,2,x",
                                        "2,,2", "4294967297,1,1"]),
    "--paper": (None, []),
    "--epsilon": (num(0.0, 50.0), ["-5", "1e30"]),
    "--restitution": (num(0.05, 1.0), ["1.0000001", "2", "1e-9"]),
    "--gamma-n": (num(1e-12, 1e-9, log=True), ["5e-4", "1e-3"]),
    "--stiff-damping": (None, []),
    "--unclamped": (None, []),
    "--friction": (num(0.0, 1.0), ["-0.1", "1e10"]),
    "--dt": (num(1e-10, 1e-9, log=True), ["1e-8", "1e-6", "1e-20"]),
    "--steps-per-contact": (integer(5, 100), ["0", "1", "1e9"]),
    "--rayleigh-fraction": (num(0.05, 1.0), ["0", "5", "1e-9"]),
    "--end-time": (num(1e-7, 4e-6, log=True), ["1e-12", "1", "1e10"]),
    "--until-relaxed": (None, []),
    "--relax-threshold": (num(1e-6, 1e-1, log=True), ["0", "10"]),
    "--relax-hold": (num(1e-8, 1e-6, log=True), ["0", "1e10"]),
    "--seed": (integer(0, 2 ** 31), ["-5", "1.5"]),
    "--realizations": (integer(1, 3), ["0", "10001", "1000"]),
    "--threads": (integer(1, 4), ["0", "1025", "100"]),
    "--output-interval": (num(1e-7, 1e-6, log=True), ["1e-30", "1e-12"]),
    "--snapshot-interval": (num(1e-7, 2e-6, log=True), ["1e-30", "1e-12"]),
    "--checkpoint-interval": (num(1e-7, 2e-6, log=True), ["1e-30", "1e-12"]),
    "--max-memory": (num(0.5, 16.0), ["1e-9", "1e-6"]),
    "--resume": (const("/nonexistent/run"), ["/", "/dev/null", "."]),
    "--quiet": (None, []),
    "--bogus": (const("1"), []),
}
COLLISION = {
    "--radius1": (num(1e-8, 1e-6, log=True), ["1e-30", "1e30"]),
    "--radius2": (num(1e-8, 1e-6, log=True), ["1e-30", "1e30"]),
    "--density": (num(100.0, 2e4), ["1e-30", "1e30"]),
    "--young": (num(1e6, 1e11, log=True), ["1e30", "1e-30"]),
    "--poisson": (num(-0.9, 0.49), ["0.5", "-1", "0.7"]),
    "--friction": (num(0.0, 1.0), ["-0.1"]),
    "--gamma-n": (num(1e-12, 1e-9, log=True), ["5e-4"]),
    "--restitution": (num(0.05, 1.0), ["1.5", "1e-9"]),
    "--speed": (num(1e-3, 10.0, log=True), ["100", "1000", "1e-30"]),
    "--angle": (num(0.0, 89.0), ["90", "-1", "89.9999"]),
    "--max-overlap-ratio": (num(0.01, 0.5), ["-1", "100"]),
    "--dt": (num(1e-12, 1e-10, log=True), ["1e-20", "1e-3"]),
    "--stiff-damping": (None, []),
    "--unclamped": (None, []),
    "--end-time": (num(1e-9, 1e-7, log=True), ["-1", "0", "1e300"]),
    "--trace": (const("trace.csv"), ["/nonexistent/trace.csv", ""]),
    "--json": (None, []),
    "--bogus": (const("1"), []),
}
ROTATION = {
    "--scheme": (lambda r: r.choice(["iqa", "iqa3", "nosquish", "fincham", "euler"]), ["IQA", "rk4", ""]),
    "--inertia": (vec(3, num(0.1, 10.0)), ["1,2", "0,1,1", "-1,1,1", "1,1,1,1"]),
    "--omega": (vec(3, num(-10.0, 10.0)), ["1,2", "1e300,0,0", "nan,0,0"]),
    "--dt": (num(1e-5, 1e-2, log=True), ["1e-300"]),
    "--steps": (integer(0, 3000), ["1e3", "1000000000000", "1000000000001"]),
    "--every": (integer(1, 100), ["0"]),
    "--q0": (lambda r: r.choice(["1,0,0,0", "0,1,0,0", "0.5,0.5,0.5,0.5"]), ["2,0,0,0", "0,0,0,0", "1,0,0"]),
    "--dipole": (vec(3, num(-1.0, 1.0)), ["1,2"]),
    "--field": (vec(3, num(-1.0, 1.0)), ["inf,0,0"]),
    "--bogus": (const("1"), []),
}
# analyze_packing reads a fixture written once per run (fixture_dump): 27 paper triplets on a
# 3 x 3 x 3 lattice of 0.8 µm cells, random orientations, in walls [0, 2.4 µm]^3.
FIXTURE_WALLS = "0,2.4e-6,0,2.4e-6,0,2.4e-6"
ANALYZE = {
    "--lammps-dump": (lambda r: r.choice(["FIXTURE", "FIXTURE"]), ["/nonexistent.dump", "/dev/null", ".", "GARBAGE"]),
    "--walls": (const(FIXTURE_WALLS), ["0,1,0,1,0", "0,2.4e-6,0,2.4e-6,2.4e-6,0", "0,1e-300,0,1e-300,0,1e-300",
                                       "nan,1,0,1,0,1", "0,1e300,0,1e300,0,1e300", "0,0.3e-6,0,0.3e-6,0,0.3e-6"]),
    "--final-csv": (const("/nonexistent_run"), ["/", "/dev/null"]),
    "--centres": (lambda r: r.choice(["shape", "mass"]), ["Shape", "com"]),
    "--length-unit": (const("1"), ["0", "1e-6", "1e6"]),
    "--out": (const("OUT"), []),  # (an unwritable folder is exit 1 by design, tested apart)
    "--bogus": (const("1"), []),
}
ANALYZE_BASE = {"--lammps-dump": "FIXTURE", "--walls": FIXTURE_WALLS, "--out": "OUT"}


def fixture_dump(path, seed=3):
    """27 Σ2v(2π/3) triplets (a = 0.1, b = 0.2, d = 0.225 µm) at the centres of 0.8 µm cells, random
    orientations, as a LAMMPS text dump with masses; and a garbage file beside it."""
    r = random.Random(seed)
    a, b, d, half = 0.1e-6, 0.2e-6, 0.225e-6, math.pi / 3
    body = [(0.0, 0.0, 0.0, b), (d * math.cos(half), d * math.sin(half), 0.0, a),
            (d * math.cos(half), -d * math.sin(half), 0.0, a)]
    lines, atom = [], 0
    for k in range(27):
        cx, cy, cz = [(v + 0.5) * 0.8e-6 for v in (k % 3, (k // 3) % 3, k // 9)]
        q = [r.gauss(0, 1) for _ in range(4)]
        n = math.sqrt(sum(v * v for v in q))
        w, x, y, z = (v / n for v in q)
        rot = [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
               [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
               [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]
        for (px, py, pz, rad) in body:
            atom += 1
            pos = [c + sum(rot[i][j] * v for j, v in enumerate((px, py, pz))) for i, c in enumerate((cx, cy, cz))]
            mass = 4 / 3 * math.pi * rad ** 3 * 1672.91
            lines.append(f"{atom} {k + 1} 1 {pos[0]!r} {pos[1]!r} {pos[2]!r} {rad!r} {mass!r}")
    with open(path, "w") as f:
        f.write(f"ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n{atom}\nITEM: BOX BOUNDS ff ff ff\n"
                "0 2.4e-6\n0 2.4e-6\n0 2.4e-6\nITEM: ATOMS id mol type x y z radius mass\n" + "\n".join(lines) + "\n")
    with open(os.path.join(os.path.dirname(path), "garbage.dump"), "w") as f:
        f.write("ITEM: TIMESTEP\nx\n")


ROTATION_BASE = {"--scheme": "iqa", "--inertia": "1,2,3", "--omega": "1,0.5,0", "--dt": "1e-3", "--steps": "200",
                 "--every": "20"}

# Columns where NaN is a documented "no data" entry (docs/outputs.md).
NAN_ALLOWED = re.compile(r"(relaxation_time.*|.*_err|cpu_seconds(_mean)?)$")  # (CPU: R side by side on teams)
EMPTY_BOX = re.compile(r"(phi|phi_whole_bodies|phi_selected|z|z_offset_0\.05|z_ratio_1\.15|box_top|"
                       r"zeta_(n|lj)_(mean|max))(_mean)?$")  # nan: no centre in the box


def value_for(r, spec):
    gen, bad = spec
    if gen is None:
        return None
    if r.random() < 0.55:
        return gen(r)
    return r.choice(bad + EDGE)


def make_case(r, tool):
    table = {"triplet_packing": TRIPLET, "collision": COLLISION, "rotation_trajectory": ROTATION,
             "analyze_packing": ANALYZE}[tool]
    flags = r.sample(sorted(table), r.randint(1, 4))
    args = []
    if tool in ("rotation_trajectory", "analyze_packing"):
        base = dict(ROTATION_BASE if tool == "rotation_trajectory" else ANALYZE_BASE)
        for f in flags:
            if f in base and r.random() < 0.25:
                del base[f]  # a required flag left out
            else:
                base[f] = value_for(r, table[f])
        for f, v in base.items():
            args += [f] if v is None else [f, v]
        return args
    if tool == "collision" and r.random() < 0.8:
        args += ["--restitution", "0.5"]  # the damping most cases give (leaving both out is a case too)
    for f in flags:
        v = value_for(r, table[f])
        if v is None:
            args.append(f)
        elif r.random() < 0.05:
            args.append(f)  # the value missing
        elif r.random() < 0.1:
            args.append(f"{f}={v}")
        else:
            args += [f, v]
    if r.random() < 0.05:
        args += args[-2:]  # a repeated flag
    return args


CONFIG_FAULTS = ["repeat", "list", "section", "eqeq", "quote", "noeq", None]


def toml_value(v):
    """A command-line value as a --config file writes it: a list, a bare number or a quoted string."""
    if "," in v:
        return "[" + ", ".join(v.split(",")) + "]"
    if re.fullmatch(r"[-+0-9.eE]+", v):
        return v
    return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'


def make_config(r, tool):
    """A --config file's lines (valid ones from the tool's table) and the line number of its fault
    (None: no fault)."""
    table = {"triplet_packing": TRIPLET, "collision": COLLISION, "rotation_trajectory": ROTATION,
             "analyze_packing": ANALYZE}[tool]
    keys = [k for k in sorted(table) if k != "--bogus" and table[k][0] is not None and k not in
            ("--resume", "--out", "--lammps-dump", "--final-csv", "--trace")]
    lines = ["# fuzz_flags: a configuration"]
    for k in r.sample(keys, r.randint(1, 3)):
        lines.append(f"{k[2:]} = {toml_value(table[k][0](r))}")
    fault = r.choice(CONFIG_FAULTS)
    key = lines[-1].split(" = ")[0]
    bad = {"repeat": lines[-1], "list": f"{key} = [4, 4", "section": "[section]", "eqeq": f"{key} == 0.9",
           "quote": f'{key} = "unclosed', "noeq": key, None: None}[fault]
    if bad is None:
        return "\n".join(lines) + "\n", None
    at = r.randint(2, len(lines))  # (after the comment; a repeat after its first)
    lines.insert(at if fault != "repeat" else len(lines), bad)
    return "\n".join(lines) + "\n", (at if fault != "repeat" else len(lines) - 1) + 1


TRACE_KINDS = ["symlink", "fifo", "device"]


def make_trace_target(folder, kind):
    """A --trace target of the given kind in `folder`; (path, kind made, what to check after)."""
    if kind == "device":
        path = os.path.join(folder, "null")
        try:
            os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
            return path, kind
        except PermissionError:
            kind = "symlink"
    if kind == "fifo":
        path = os.path.join(folder, "pipe")
        os.mkfifo(path)
        return path, kind
    target = os.path.join(folder, "target.csv")
    with open(target, "w") as f:
        f.write("old\n")
    path = os.path.join(folder, "link.csv")
    os.symlink("target.csv", path)
    return path, "symlink"


def trace_target_kept(path, kind):
    st = os.lstat(path)
    return {"symlink": stat.S_ISLNK, "fifo": stat.S_ISFIFO, "device": stat.S_ISCHR}[kind](st.st_mode)


OUT_KINDS = ["file", "fifo", "symlink", "busy"]


def make_out_target(folder, kind):
    """A triplet_packing --out of the given kind in `folder`: an existing regular file or FIFO (to
    be refused, exit 2, and left as it was), a symbolic link to a folder (used through it, the link
    kept), or a folder whose lock this process holds (a run in progress: refused, exit 2). Returns
    (path, kind, lock file object or None)."""
    path = os.path.join(folder, "run")
    if kind == "file":
        with open(path, "w") as f:
            f.write("old\n")
    elif kind == "fifo":
        os.mkfifo(path)
    elif kind == "symlink":
        os.makedirs(os.path.join(folder, "real_run"))
        os.symlink("real_run", path)
    else:
        os.makedirs(path)
        lock = open(os.path.join(path, ".lock"), "w")
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return path, kind, lock
    return path, kind, None


def out_target_problems(path, kind, rc, err):
    """What is wrong after a case whose --out was made by make_out_target."""
    problems = []
    st = os.lstat(path)
    kept = {"file": stat.S_ISREG, "fifo": stat.S_ISFIFO, "symlink": stat.S_ISLNK, "busy": stat.S_ISDIR}[kind]
    if not kept(st.st_mode):
        problems.append(f"the --out {kind} {path} was replaced")
    if kind == "file" and open(path).read() != "old\n":
        problems.append(f"the --out file {path} was written")
    # (a case may be refused earlier for a flag of its own, exit 2 naming that flag: what must hold
    # is that it never runs into such a folder, and that the folder's refusal names it)
    if kind in ("file", "fifo") and (rc == 0 or (re.search(r"--out(?![-a-z])", err) and "not a folder" not in err)):
        problems.append(f"an --out that is a {kind} not refused naming it: exit {rc}, {err.strip()[:200]}")
    if kind == "busy" and (rc == 0 or (rc == 2 and "lock" in err and "in use by another run" not in err)):
        problems.append(f"an --out in use by another run not refused: exit {rc}, {err.strip()[:200]}")
    if kind == "busy" and set(os.listdir(path)) != {".lock"}:
        problems.append(f"a run wrote into a folder in use: {sorted(os.listdir(path))}")
    return problems


class FifoReader(threading.Thread):
    """Drains a FIFO while a case runs (non-blocking: a tool that exits before opening it leaves
    no reader waiting), so that a writer's open finds a reader and its writes never fill the pipe."""

    def __init__(self, path):
        super().__init__(daemon=True)
        self.fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        self.done = threading.Event()
        self.data = b""

    def run(self):
        while True:
            try:
                chunk = os.read(self.fd, 65536)
            except BlockingIOError:
                chunk = None
            if chunk:
                self.data += chunk
                continue
            if self.done.is_set():
                break
            time.sleep(0.01)
        os.close(self.fd)


def non_finite(text):
    return re.search(r"(?<![a-z_])-?(nan|inf)(?![a-z_])", text, re.IGNORECASE) is not None


def check_csvs(folder, args):
    """Every number in the CSVs finite, apart from the documented "no data" entries; z too in a
    scene one cell thin (no body centre inside the virtual box: docs/outputs.md)."""
    cells = [a for k, a in enumerate(args[1:]) if args[k] == "--cells"]
    cells += [a.split("=", 1)[1] for a in args if a.startswith("--cells=")]
    cells = cells or ["2,2,2"]
    try:
        thin = "1" in cells[-1].split(",")
    except ValueError:
        thin = False
    bad = []
    for root, _, files in os.walk(folder):
        for name in files:
            if not name.endswith(".csv"):
                continue
            with open(os.path.join(root, name), newline="") as f:
                rows = list(csv.reader(f))
            if not rows:
                bad.append(f"{name} is empty")
                continue
            head = rows[0]
            for row in rows[1:]:
                for k, cell in enumerate(row):
                    try:
                        v = float(cell)
                    except ValueError:
                        bad.append(f"{name}: '{cell}' in column {head[k]} is not a number")
                        continue
                    if math.isfinite(v):
                        continue
                    col = head[k] if k < len(head) else "?"
                    g6_empty = name.startswith("g6") and col != "r" and row[-1] == "0"
                    empty_box = thin and EMPTY_BOX.match(col) is not None and cell == "nan"
                    if not (NAN_ALLOWED.match(col) or g6_empty or empty_box):
                        bad.append(f"{name}: {cell} in column {col}")
                        break
    return bad


def run_case(binary, tool, args, timeout, work, extra=None):
    out = None
    full = list(args)
    extra = extra or {}
    if extra:
        out = tempfile.mkdtemp(dir=work)
    config_line, trace, reader, out_target = None, None, None, None
    if "config" in extra:
        text, config_line = extra["config"]
        config = os.path.join(out, "case.toml")
        with open(config, "w") as f:
            f.write(text)
        full += ["--config", config]
    if "trace" in extra:
        trace = make_trace_target(out, extra["trace"])
        full = [x for k, x in enumerate(full) if x != "--trace" and (k == 0 or full[k - 1] != "--trace")]
        full = [x for x in full if not x.startswith("--trace=")] + ["--trace", trace[0]]
        if trace[1] == "fifo":
            reader = FifoReader(trace[0])
            reader.start()
    if tool == "triplet_packing":
        out = out or tempfile.mkdtemp(dir=work)
        base = ["--end-time", "2e-6", "--max-steps", "2e5", "--quiet", "--out", os.path.join(out, "run")]
        if "--paper" not in full:
            base = ["--cells", "2,2,2"] + base  # (--paper sets the cells itself)
        full = base + full
        if "out" in extra:
            out_target = make_out_target(out, extra["out"])
            full = [x for k, x in enumerate(full) if x != "--out" and (k == 0 or full[k - 1] != "--out")]
            full = [x for x in full if not x.startswith("--out=")] + ["--out", out_target[0]]
    if tool == "analyze_packing":
        out = out or tempfile.mkdtemp(dir=work)
        subst = {"FIXTURE": os.path.join(work, "fixture.dump"), "GARBAGE": os.path.join(work, "garbage.dump"),
                 "OUT": os.path.join(out, "analysed")}
        full = [subst.get(x, x) for x in full]
    try:
        # (in the case's own folder: a repeated or fuzzed --out is a relative path, kept out of the
        # caller's directory and removed with the case)
        p = subprocess.run([binary] + full, capture_output=True, text=True, timeout=timeout,
                           errors="replace", cwd=out or work)
    except subprocess.TimeoutExpired:
        if reader:
            reader.done.set()
        return "hang", f"no exit within {timeout} s", full
    finally:
        if reader:
            reader.done.set()
            reader.join()
    rc, err = p.returncode, p.stderr
    problems = []
    if config_line is not None:
        head = f"{tool}: --config {os.path.join(out, 'case.toml')}:{config_line}: "
        if rc != 2 or not err.startswith(head):
            problems.append(f"a --config fault at line {config_line} not refused with exit 2 and '{head}': "
                            f"exit {rc}, {err.strip()[:200]}")
    if trace and not trace_target_kept(*trace):
        problems.append(f"the --trace {trace[1]} {trace[0]} was replaced")
    if out_target:
        problems += out_target_problems(out_target[0], out_target[1], rc, err)
        if out_target[2]:
            out_target[2].close()
    if re.search(r"Sanitizer|runtime error|terminate called|Aborted|Segmentation", err):
        problems.append("crash report: " + err.strip().splitlines()[0])
    if rc == 0:
        if non_finite(p.stdout) and tool not in ("triplet_packing", "analyze_packing"):  # (they echo paths)
            problems.append("NaN or inf on stdout")
        if out:
            problems += check_csvs(out, full)
        outcome = "exit 0"
    elif rc in (2, 3):
        lines = [l for l in err.strip().splitlines() if l.strip()]
        if not lines or not lines[0].startswith(tool + ": "):
            problems.append(f"exit {rc} without a '{tool}: ' message: {err.strip()[:200]}")
        elif len(lines) > 2:
            problems.append(f"exit {rc} with {len(lines)} lines: {err.strip()[:300]}")
        elif "nan" in lines[0].lower() and not any("nan" in x.lower() for x in full):
            problems.append(f"exit {rc}, a NaN the input did not give in the message: {lines[0]}")
        outcome = f"exit {rc}"
    else:
        problems.append(f"exit {rc}: {err.strip()[:300]}")
        outcome = f"exit {rc}"
    if out:
        shutil.rmtree(out, ignore_errors=True)
    return ("fail" if problems else outcome), "; ".join(problems) or (err.strip().splitlines() or [""])[0], full


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--build", default="build/release")
    p.add_argument("--cases", type=int, default=1200)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--timeout", type=float, default=60.0)
    p.add_argument("--show", type=int, default=3, help="messages shown per outcome and tool")
    a = p.parse_args()
    binaries = {t: os.path.abspath(os.path.join(a.build, "examples", t, t)) for t in ("triplet_packing", "collision",
                                                                        "rotation_trajectory", "analyze_packing")}
    for t, b in binaries.items():
        if not os.access(b, os.X_OK):
            print(f"fuzz_flags: {b} not built (cmake --build {a.build} --target {t})", file=sys.stderr)
            return 2
    r = random.Random(a.seed)
    tools = ["triplet_packing"] * 5 + ["collision"] * 3 + ["rotation_trajectory"] * 2 + ["analyze_packing"] * 2
    cases = [(t, make_case(r, t)) for t in (r.choice(tools) for _ in range(a.cases))]
    # The extras draw from their own generator, so that a seed's flag cases stay those it had.
    rx = random.Random(a.seed + 7919)
    ro = random.Random(a.seed + 104729)  # (the --out targets: their own, so rx's extras stay as they were)
    extras = []
    for t, _ in cases:
        extra = {}
        if rx.random() < 0.15:
            extra["config"] = make_config(rx, t)
        if t == "collision" and rx.random() < 0.2:
            extra["trace"] = rx.choice(TRACE_KINDS)
        if t == "triplet_packing" and "config" not in extra and ro.random() < 0.15:
            extra["out"] = ro.choice(OUT_KINDS)
        extras.append(extra)
    work = tempfile.mkdtemp(prefix="grains_fuzz_")
    fixture_dump(os.path.join(work, "fixture.dump"))
    results = []
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as ex:
        futures = [ex.submit(run_case, binaries[t], t, args, a.timeout, work, extra)
                   for (t, args), extra in zip(cases, extras)]
        for (t, _), f in zip(cases, futures):
            results.append((t,) + f.result())
    shutil.rmtree(work, ignore_errors=True)
    counts = {}
    for t, outcome, _, _ in results:
        counts[(t, outcome)] = counts.get((t, outcome), 0) + 1
    config_cases = sum(1 for e in extras if "config" in e)
    config_faults = sum(1 for e in extras if "config" in e and e["config"][1] is not None)
    trace_cases = sum(1 for e in extras if "trace" in e)
    out_cases = sum(1 for e in extras if "out" in e)
    print(f"# Flag fuzz: {len(results)} cases, seed {a.seed}, time bound {a.timeout:g} s; {config_cases} with "
          f"a --config file ({config_faults} with a fault), {trace_cases} with a --trace that is no regular file, "
          f"{out_cases} with an --out that is a file, a FIFO, a link or a folder in use\n")
    print("| tool | outcome | cases |")
    print("| --- | --- | --- |")
    for (t, outcome), n in sorted(counts.items()):
        print(f"| {t} | {outcome} | {n} |")
    shown = {}
    print("\nSample messages:")
    for t, outcome, msg, args in results:
        if outcome in ("exit 2", "exit 3") and shown.get((t, outcome), 0) < a.show:
            shown[(t, outcome)] = shown.get((t, outcome), 0) + 1
            print(f"- `{t} {' '.join(args)}` -> {outcome}: {msg}")
    fails = [(t, msg, args) for t, outcome, msg, args in results if outcome in ("fail", "hang")]
    for t, msg, args in fails:
        print(f"FAIL: {t} {' '.join(repr(x) for x in args)}: {msg}")
    print("fuzz_flags: " + ("passed" if not fails else f"{len(fails)} FAILED"))
    return 0 if not fails else 1


if __name__ == "__main__":
    sys.exit(main())

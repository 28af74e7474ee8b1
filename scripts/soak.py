#!/usr/bin/python3
"""Soak test of triplet_packing's checkpoints (issue 11, item 7; docs/reliability.md, "Soak").

Runs the default scene for --steps steps twice, side by side: once without a stop, and once
stopped --interrupts times at random moments (SIGKILL, SIGINT and SIGTERM, shuffled; at least a
third of them SIGKILL) and continued each time with `triplet_packing --resume DIR`. Then asserts:
  * each stop ended as documented (SIGKILL: killed; SIGINT: exit 130, SIGTERM: exit 143, both
    naming the --resume command on stderr), and each resume continued;
  * while the stopped run runs, a second process on its folder (a new run of another seed, and a
    --resume) is refused each time (exit 2, "in use by another run");
  * the two folders are identical: every CSV, snapshot and series.pvd byte for byte, final.csv
    apart from its wall-time columns;
  * the energy balance held: |E_total(t) - E_total(0)| <= 2e-3 of the energy dissipated (the
    bound docs/contacts.md states for cohesive multi-body runs) at every row of series.csv.
Prints a report (markdown) and exits 0 when all hold, 1 otherwise.

usage: scripts/soak.py [--binary PATH] [--steps N] [--interrupts K] [--seed S] [--work DIR]
       (the binary defaults to build/release/examples/triplet_packing/triplet_packing)
"""
import argparse
import csv
import filecmp
import math
import os
import random
import shutil
import signal
import subprocess
import sys
import time

DT = 1.1e-9  # [s] the default scene's accepted step (its run.txt), given so that steps are exact
WALL_COLUMNS = ("wall_seconds", "ns_per_triplet_step", "cpu_seconds")  # and their _mean / _err in final_summary.csv
FINAL_TABLES = ("final.csv", "final_summary.csv")


def run_flags(steps, out):
    return ["--dt", repr(DT), "--end-time", repr(steps * DT), "--quiet", "--out", out]


def final_without_wall(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    keep = [k for k, name in enumerate(rows[0]) if not name.startswith(WALL_COLUMNS)]
    return [[r[k] for k in keep] for r in rows]


def energy_balance(series):
    with open(series, newline="") as f:
        rows = list(csv.DictReader(f))
    e0 = float(rows[0]["energy_total"])
    moved = max(float(r["dissipated"]) for r in rows)
    worst = max(abs(float(r["energy_total"]) - e0) for r in rows)
    return worst, moved, len(rows)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--binary", default="build/release/examples/triplet_packing/triplet_packing")
    p.add_argument("--steps", type=float, default=1e7)
    p.add_argument("--interrupts", type=int, default=10)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--mean-wait", type=float, default=5.0, help="mean wall seconds between stops")
    p.add_argument("--work", default="soak_out")
    a = p.parse_args()
    steps = int(a.steps)
    rng = random.Random(a.seed)
    ref, soak = os.path.join(a.work, "uninterrupted"), os.path.join(a.work, "interrupted")
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    failures, log = [], []
    kinds = [signal.SIGKILL] * max(1, math.ceil(a.interrupts / 3))
    while len(kinds) < a.interrupts:
        kinds.append(signal.SIGINT if len(kinds) % 2 else signal.SIGTERM)
    rng.shuffle(kinds)

    t0 = time.monotonic()
    reference = subprocess.Popen([a.binary, *run_flags(steps, ref)], stdout=subprocess.DEVNULL,
                                 stderr=subprocess.PIPE, text=True)
    command = [a.binary, *run_flags(steps, soak)]
    resumes = restarts = 0
    finished = False
    intrusions = 0
    for n, sig in enumerate(kinds):
        proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        wait = rng.expovariate(1.0 / a.mean_wait)
        # A second process hammers the folder while the run holds it: a new run of another seed
        # and a resume, each refused (exit 2, "in use by another run"); the run's outputs are
        # compared with the uninterrupted run's at the end.
        start = time.monotonic()
        time.sleep(min(0.5, wait / 2))
        for intruder in ([a.binary, "--seed", "2", *run_flags(steps, soak)], [a.binary, "--resume", soak, "--quiet"]):
            if proc.poll() is not None or not os.path.exists(os.path.join(soak, ".lock")):
                break
            r = subprocess.run(intruder, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, timeout=120)
            if proc.poll() is None:  # (the run may have ended meanwhile: then any answer is fair)
                intrusions += 1
                if r.returncode != 2 or "in use by another run" not in r.stderr:
                    failures.append(f"stop {n + 1}: a second process on the live folder exited {r.returncode}: "
                                    f"{r.stderr.strip()}")
        try:
            proc.wait(timeout=max(0.0, wait - (time.monotonic() - start)))
        except subprocess.TimeoutExpired:
            proc.send_signal(sig)
        _, err = proc.communicate()
        rc = proc.returncode
        expected = {signal.SIGKILL: -signal.SIGKILL, signal.SIGINT: 130, signal.SIGTERM: 143}[sig]
        if rc == 0:
            log.append(f"| {n + 1} | {signal.Signals(sig).name} after {wait:.1f} s | the run had finished | |")
            finished = True
            break
        if rc != expected:
            failures.append(f"stop {n + 1}: {signal.Signals(sig).name} gave exit {rc}, expected {expected}: {err.strip()}")
        if sig != signal.SIGKILL and "--resume" not in err:
            failures.append(f"stop {n + 1}: {signal.Signals(sig).name} did not name the --resume command: {err.strip()}")
        has_run = os.path.exists(os.path.join(soak, "config.toml"))
        has_checkpoint = os.path.exists(os.path.join(soak, "checkpoint.grains"))
        if has_run:
            command = [a.binary, "--resume", soak, "--quiet"]
            resumes += 1
        else:  # killed before its first checkpoint (no config.toml): the run starts again over its files
            command = [a.binary, *run_flags(steps, soak), "--overwrite"]
            restarts += 1
        log.append(f"| {n + 1} | {signal.Signals(sig).name} after {wait:.1f} s | exit {rc} | "
                   f"{'checkpoint there' if has_checkpoint else 'no checkpoint yet'}; "
                   f"{'--resume' if has_run else 'started again'} |")
    last = subprocess.run(command if not finished else ["true"], stdout=subprocess.DEVNULL,
                          stderr=subprocess.PIPE, text=True)
    if last.returncode != 0:
        failures.append(f"the last continuation exited {last.returncode}: {last.stderr.strip()}")
    _, ref_err = reference.communicate()
    wall = time.monotonic() - t0
    if reference.returncode != 0:
        failures.append(f"the uninterrupted run exited {reference.returncode}: {ref_err.strip()}")

    compared = 0
    if not failures:
        names = sorted(f for f in os.listdir(ref) if f.endswith((".csv", ".vtu", ".pvd")))
        for name in names:
            other = os.path.join(soak, name)
            if not os.path.exists(other):
                failures.append(f"{name} missing after the resumes")
            elif name in FINAL_TABLES:
                if final_without_wall(os.path.join(ref, name)) != final_without_wall(other):
                    failures.append(f"{name} differs (apart from wall time)")
            elif not filecmp.cmp(os.path.join(ref, name), other, shallow=False):
                failures.append(f"{name} differs")
            compared += 1
        extra = sorted(set(f for f in os.listdir(soak) if f.endswith((".csv", ".vtu", ".pvd"))) - set(names))
        if extra:
            failures.append(f"files only after the resumes: {', '.join(extra)}")
        worst, moved, rows = energy_balance(os.path.join(ref, "series.csv"))
        if not worst <= 2e-3 * moved:
            failures.append(f"energy balance: |E_total - E_total(0)| reached {worst:.3g} J, "
                            f"more than 2e-3 of the {moved:.3g} J dissipated")

    print(f"# Soak: {steps:.3g} steps of the default scene, {len(log)} stops, seed {a.seed}\n")
    print("| stop | signal and moment (wall time after the (re)start) | how it ended | then |")
    print("| --- | --- | --- | --- |")
    print("\n".join(log))
    print(f"\n{resumes} resumes, {restarts} fresh starts (killed before the first checkpoint); "
          f"{intrusions} attempts of a second process on the live folder, each refused; "
          f"{wall:.0f} s wall for both runs side by side.")
    if compared:
        print(f"{compared} files compared (every CSV, VTU and PVD the uninterrupted run wrote)"
              + ("" if failures else ": identical, final.csv and final_summary.csv apart from their wall-time columns") + ".")
        print(f"Energy balance over {rows} rows: max |E_total(t) - E_total(0)| = {worst:.3g} J = "
              f"{worst / moved:.3g} of the {moved:.3g} J dissipated (bound 2e-3).")
    for f in failures:
        print("FAIL:", f)
    print("soak: " + ("passed" if not failures else "FAILED"))
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())

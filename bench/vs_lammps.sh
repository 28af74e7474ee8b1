#!/usr/bin/env bash
# grains against LAMMPS on the paper's triplet scene, side by side in one run.
#
#   bench/vs_lammps.sh            # ROUNDS=3 NSTEPS=20000 BUILD=build/release by default
#
# Alternates, ROUNDS times: LAMMPS's `fall` and `dense` cases (bench/lammps/in.time, 1 rank,
# NSTEPS steps each) and grains' matching benchmarks (bench_step: BM_StepDilute/3000 for `fall`,
# BM_StepPacked/3000 for `dense`), so that the machine's load hits both alike; prints ns per
# triplet-step of every run, the medians and the ratios LAMMPS / grains. The first run also makes
# LAMMPS's lattice (bench/lammps/make_scene.py) and settles its packed bed (bench/lammps/in.settle,
# 150 000 steps, minutes), kept in WORK for later runs.
#
# Needs Debian's lammps (apt-get install lammps) and /usr/bin/python3 with numpy. Environment:
# ROUNDS, NSTEPS, BUILD (grains build folder, configured in Release), WORK (LAMMPS work folder,
# default $BUILD/lammps-work), GRAINS_BENCH_BED (passed to bench_step, see bench/bench_step.cpp).
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
ROUNDS=${ROUNDS:-3}
NSTEPS=${NSTEPS:-20000}
BUILD=${BUILD:-$top/build/release}
WORK=${WORK:-$BUILD/lammps-work}
PY=/usr/bin/python3
inputs=$top/bench/lammps

command -v lmp > /dev/null || { echo "vs_lammps: needs LAMMPS's lmp (apt-get install lammps)" >&2; exit 2; }
"$PY" -c 'import numpy' 2> /dev/null || { echo "vs_lammps: needs numpy for $PY (apt-get install python3-numpy)" >&2; exit 2; }
[ -f "$BUILD/CMakeCache.txt" ] || cmake -S "$top" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$BUILD" --target bench_step > /dev/null
logs=$BUILD/vs-lammps-logs
mkdir -p "$logs" "$WORK"
cp "$inputs"/in.scene "$inputs"/in.settle "$inputs"/in.time "$WORK"/
results=$logs/results.tsv
: > "$results"

cd "$WORK"
[ -f data.triplets ] && [ -f bodies.txt ] || "$PY" "$inputs/make_scene.py" > make_scene.txt
if [ ! -f settled.restart ] || [ ! -f settled.restart.rigid ]; then
  echo "# settling LAMMPS's packed bed once (bench/lammps/in.settle) ..."
  OMP_NUM_THREADS=1 lmp -in in.settle -log "$logs/log.settle" -screen none
fi

echo "# $(date -u +%FT%TZ)  $(nproc) cpus, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')"
echo "# grains $(git -C "$top" describe --always --dirty 2>/dev/null || echo '?'), $(lmp -h | sed -n 2p | sed 's/^ *//'); $NSTEPS LAMMPS steps per case, $ROUNDS rounds"
for r in $(seq 1 "$ROUNDS"); do
  for mode in fall dense; do
    log=$logs/log.$mode.$r
    OMP_NUM_THREADS=1 lmp -in in.time -var mode $mode -var nsteps "$NSTEPS" -log "$log" -screen none
    # The first "Loop time of" line is the timed run (the second, run 0, counts the contacts).
    "$PY" - "$log" $mode >> "$results" <<'EOF'
import sys
lines = open(sys.argv[1]).read().splitlines()
loop = next(l.split() for l in lines if l.startswith("Loop time of"))
seconds, steps = float(loop[3]), int(loop[8])
contacts = next(l.split()[1] for l in lines if l.startswith("CONTACTS_PER_TRIPLET"))
print(f"lammps\t{sys.argv[2]}\t{seconds / (3000 * steps) * 1e9:.3f}\t{float(contacts):.3f}")
EOF
  done
  # One thread, as LAMMPS runs on one rank here.
  OMP_NUM_THREADS=1 "$BUILD/bench/bench_step" --benchmark_filter='BM_StepDilute/3000/|BM_StepPacked/3000/' \
    --benchmark_min_time=2 --benchmark_format=json > "$logs/grains.$r.json"
  "$PY" - "$logs/grains.$r.json" >> "$results" <<'EOF'
import json, sys
for b in json.load(open(sys.argv[1]))["benchmarks"]:
    case = "fall" if b["name"].startswith("BM_StepDilute") else "dense"
    print(f"grains\t{case}\t{b['per_triplet_step'] * 1e9:.3f}\t{b.get('sphere_contacts_per_triplet', 0):.3f}")
EOF
  echo "# round $r of $ROUNDS done"
done

"$PY" - "$results" <<'EOF'
import statistics as st, sys
rows = [l.split("\t") for l in open(sys.argv[1]).read().splitlines() if l]
ns = {}
contacts = {}
for code, case, value, z in rows:
    ns.setdefault((code, case), []).append(float(value))
    contacts[(code, case)] = z
print("| case | grains ns per triplet-step (runs) | LAMMPS ns per triplet-step (runs) | LAMMPS / grains (medians) | sphere contacts per triplet (grains, LAMMPS) |")
print("| --- | --- | --- | --- | --- |")
for case, grains_name in (("fall", "BM_StepDilute/3000"), ("dense", "BM_StepPacked/3000")):
    g, l = ns.get(("grains", case), []), ns.get(("lammps", case), [])
    if not g or not l:
        continue
    fmt = lambda v: ", ".join(f"{x:.1f}" for x in v)
    print(f"| {case} ({grains_name}) | {st.median(g):.1f} ({fmt(g)}) | {st.median(l):.1f} ({fmt(l)}) | "
          f"{st.median(l) / st.median(g):.2f} | {contacts[('grains', case)]}, {contacts[('lammps', case)]} |")
EOF

#!/usr/bin/env bash
# grains against LAMMPS on the paper's triplet scene, side by side in one run.
#
#   bench/vs_lammps.sh            # ROUNDS=3 NSTEPS=20000 BUILD=build/release by default
#
# Alternates, ROUNDS times: LAMMPS's `fall` and `dense` cases (the peer set-up in
# ../shared/peers/lammps, run through its run.sh on 1 rank, NSTEPS steps each) and grains'
# matching benchmarks (bench_step: BM_StepDilute/3000 for `fall`, BM_StepPacked/3000 for
# `dense`), so that the machine's load hits both alike; prints ns per triplet-step of every run,
# the medians and the ratios LAMMPS / grains. The first round also makes LAMMPS's lattice and
# settles its packed bed (about 5 min, kept in WORK for later runs).
#
# Needs Debian's lammps (apt-get install lammps openmpi-bin) and /usr/bin/python3. Environment:
# ROUNDS, NSTEPS, BUILD (grains build folder, configured in Release), LAMMPS_PEER (the peer
# folder), WORK (LAMMPS work folder, default $BUILD/lammps-work), GRAINS_BENCH_BED (passed to
# bench_step, see bench/bench_step.cpp).
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
ROUNDS=${ROUNDS:-3}
NSTEPS=${NSTEPS:-20000}
BUILD=${BUILD:-$top/build/release}
LAMMPS_PEER=${LAMMPS_PEER:-$top/../shared/peers/lammps}
WORK=${WORK:-$BUILD/lammps-work}
PY=/usr/bin/python3

command -v lmp > /dev/null || { echo "vs_lammps: needs LAMMPS's lmp (apt-get install lammps openmpi-bin)" >&2; exit 2; }
[ -x "$LAMMPS_PEER/run.sh" ] || { echo "vs_lammps: no LAMMPS peer set-up at $LAMMPS_PEER (set LAMMPS_PEER)" >&2; exit 2; }
[ -f "$BUILD/CMakeCache.txt" ] || cmake -S "$top" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$BUILD" --target bench_step > /dev/null
logs=$BUILD/vs-lammps-logs
mkdir -p "$logs" "$WORK"
results=$logs/results.tsv
: > "$results"

echo "# $(date -u +%FT%TZ)  $(nproc) cpus, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')"
echo "# grains $(git -C "$top" describe --always --dirty 2>/dev/null || echo '?'), $(lmp -h | sed -n 2p | sed 's/^ *//'); $NSTEPS LAMMPS steps per case, $ROUNDS rounds"
for r in $(seq 1 "$ROUNDS"); do
  WORK=$WORK NSTEPS=$NSTEPS REPEATS=1 NP_LIST=1 "$LAMMPS_PEER/run.sh" > "$logs/lammps.$r.txt"
  awk '$1 == "fall" || $1 == "dense" { if ($2 == "1" && $3 == "1") printf "lammps\t%s\t%s\t%s\n", $1, $6, $8 }' \
    "$logs/lammps.$r.txt" >> "$results"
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

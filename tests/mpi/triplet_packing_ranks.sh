#!/bin/sh
# examples/triplet_packing over MPI ranks against the run on one process (docs/mpi.md, "The
# packing tool on ranks"): every output file byte-identical but run.txt (which records the ranks),
# config.toml's out line, checkpoint.grains (another format) and final.csv's timing columns; a
# checkpoint written on 2 ranks resumed on 3 and on one process with the uninterrupted run's bits;
# a serial checkpoint and --stiff-damping refused on ranks, naming why, before any work.
#
# usage: triplet_packing_ranks.sh TOOL WORKDIR END_TIME RANKS... -- MPIEXEC FLAGS...
#   (RANKS: the rank counts whose whole runs are compared, none or more; RESUME_AT in the
#   environment: the time of the checkpoint the resumes start from, default END_TIME / 2; with
#   RESUME_CONTACTS=1 the checkpoint must hold contacts; SCENE_FLAGS: flags of every new run, such
#   as --cells; RANK_THREADS=T: the runs and resumes over ranks with --threads T, against the run
#   on one process on one thread)
set -u
tool=$1 work=$2 end=$3
shift 3
ranks=
while [ "$1" != "--" ]; do ranks="$ranks $1"; shift; done
shift
mpiexec="$*"
rm -rf "$work" && mkdir -p "$work" || exit 1
failed=0
fail() { echo "FAIL: $*"; failed=1; }
# Every file of folder $1 as folder $2 has it (but those named above).
same_outputs() {
  for f in $(ls "$1"); do
    case $f in
      run.txt|checkpoint.grains) ;;
      config.toml) grep -v '^out = ' "$1/$f" > "$work/a.toml"; grep -v '^out = ' "$2/$f" > "$work/b.toml"
                   cmp -s "$work/a.toml" "$work/b.toml" || fail "$2/$f differs from $1/$f" ;;
      final.csv|final_summary.csv)
        for d in "$1" "$2"; do
          awk -F, 'NR == 1 { for (c = 1; c <= NF; ++c) drop[c] = $c ~ /^(wall_seconds|ns_per_triplet_step|cpu_seconds)/ }
                   { s = ""; for (c = 1; c <= NF; ++c) if (!drop[c]) s = s $c ","; print s }' "$d/$f" > "$work/$(basename "$d").$f"
        done
        cmp -s "$work/$(basename "$1").$f" "$work/$(basename "$2").$f" || fail "$2/$f differs from $1/$f" ;;
      *) cmp -s "$1/$f" "$2/$f" || fail "$2/$f differs from $1/$f" ;;
    esac
  done
  [ "$(ls "$1" | wc -l)" -eq "$(ls "$2" | wc -l)" ] || fail "$2 holds other files than $1"
}
half=${RESUME_AT:-$(awk "BEGIN { printf \"%.17g\", $end / 2 }")}
threads=${RANK_THREADS:-1}
flags="${SCENE_FLAGS:-} --output-interval $(awk "BEGIN { printf \"%.17g\", $end / 20 }") --snapshot-interval $(awk "BEGIN { printf \"%.17g\", $end / 4 }") --checkpoint-interval $(awk "BEGIN { printf \"%.17g\", $end / 4 }") --quiet"

"$tool" $flags --end-time "$end" --out "$work/serial" > "$work/serial.stdout" 2> "$work/serial.stderr" ||
  { fail "the run on one process (exit $?)"; cat "$work/serial.stderr"; exit 1; }
for r in $ranks; do
  $mpiexec -np "$r" "$tool" $flags --threads "$threads" --end-time "$end" --out "$work/ranks_$r" > "$work/ranks_$r.stdout" 2> "$work/ranks_$r.stderr" ||
    { fail "the run on $r ranks (exit $?)"; cat "$work/ranks_$r.stderr"; continue; }
  same_outputs "$work/serial" "$work/ranks_$r"
  for o in serial ranks_$r; do grep -v -E '^(wall_seconds|ns_per_triplet_step|cpu_seconds) ' "$work/$o.stdout" > "$work/$o.stdout.cut"; done
  cmp -s "$work/serial.stdout.cut" "$work/ranks_$r.stdout.cut" || fail "the standard output on $r ranks differs (printed once?)"
  [ "$(grep -c 'largest accepted step' "$work/ranks_$r.stderr")" -eq 1 ] || fail "the messages on $r ranks are not printed once"
  if [ "$r" -gt 1 ]; then
    grep -q "^ranks = $r, threads per rank = $threads " "$work/ranks_$r/run.txt" ||
      fail "ranks_$r/run.txt does not record ranks = $r, threads per rank = $threads"
  fi
done

# A checkpoint on 2 ranks (the end of a run half as long) resumed on 3 and on one process.
$mpiexec -np 2 "$tool" $flags --threads "$threads" --end-time "$half" --out "$work/half" > "$work/half.stdout" 2> "$work/half.stderr" ||
  { fail "the half run on 2 ranks (exit $?)"; cat "$work/half.stderr"; }
if [ "${RESUME_CONTACTS:-0}" = 1 ]; then
  contacts=$(awk '$1 == "contacts" { print $2 }' "$work/half.stdout")
  [ "${contacts:-0}" -gt 0 ] || fail "the checkpoint at $half s holds no contact (contacts: ${contacts:-none})"
fi
cp -r "$work/half" "$work/resumed_3" && cp -r "$work/half" "$work/resumed_1"
$mpiexec -np 3 "$tool" --resume "$work/resumed_3" --threads "$threads" --end-time "$end" > "$work/resumed_3.stdout" 2> "$work/resumed_3.stderr" ||
  { fail "the resume on 3 ranks (exit $?)"; cat "$work/resumed_3.stderr"; }
"$tool" --resume "$work/resumed_1" --end-time "$end" > "$work/resumed_1.stdout" 2> "$work/resumed_1.stderr" ||
  { fail "the resume on one process (exit $?)"; cat "$work/resumed_1.stderr"; }
for d in resumed_3 resumed_1; do
  # (config.toml keeps the half run's end time and out: compared without them)
  for f in "$work/serial/config.toml" "$work/$d/config.toml"; do grep -v '^end-time = ' "$f" > "$f.cut"; mv "$f.cut" "$f"; done
  same_outputs "$work/serial" "$work/$d"
done

# The refusals (on one thread per rank; with RANK_THREADS the runs above are the point).
[ "$threads" -eq 1 ] || exit $failed
# A checkpoint of the run on one process, resumed on 2 ranks: refused, exit 2, nothing changed.
"$tool" $flags --end-time "$half" --out "$work/serial_half" > /dev/null 2>&1 || fail "the serial half run"
cp -r "$work/serial_half" "$work/serial_half_before"
$mpiexec -np 2 "$tool" --resume "$work/serial_half" --end-time "$end" > /dev/null 2> "$work/refused.stderr"
rc=$?
[ $rc -eq 2 ] || fail "a serial checkpoint resumed on 2 ranks exited $rc, not 2"
grep -q "was written by a run on one process" "$work/refused.stderr" || fail "the refusal does not say why"
[ "$(grep -c 'triplet_packing' "$work/refused.stderr")" -eq 1 ] || fail "the refusal is not printed once"
# (.lock holds the pid of the last process that looked)
diff -r -x .lock "$work/serial_half" "$work/serial_half_before" > /dev/null || fail "the refused resume changed the folder"
# The stiff damping over ranks: refused by name before any work (no folder made).
$mpiexec -np 2 "$tool" --gamma-n 1e-10 --stiff-damping --end-time "$end" --quiet --out "$work/stiff" > /dev/null 2> "$work/stiff.stderr"
rc=$?
[ $rc -eq 2 ] || fail "--stiff-damping on 2 ranks exited $rc, not 2"
grep -q -- "--stiff-damping cannot run over MPI ranks" "$work/stiff.stderr" || fail "the stiff damping's refusal does not name it"
[ ! -e "$work/stiff" ] || fail "the refused stiff run made its folder"
exit $failed

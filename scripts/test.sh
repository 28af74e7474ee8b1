#!/usr/bin/env bash
# Builds grains with warnings as errors and runs the whole test suite, then runs it once more
# under AddressSanitizer + UndefinedBehaviorSanitizer. Installs missing Debian packages first.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/check-format.sh  # one style: every tracked C++ source as clang-format-14 makes it
jobs=$(nproc)

# The benchmarks are checked, not built: no test runs them, and the front end (-fsyntax-only) finds
# what a change breaks in them; `cmake --build build/release --target <bench>` builds one.
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DGRAINS_WERROR=ON \
      -DGRAINS_BENCH_SYNTAX_ONLY=ON
# Sanitizers: the library's run-time tests, without the whole-bed runs labelled slow (their
# physics is in the unit tests that do run here). No benchmarks, no header check and no
# command-line tools: the tools are built once, in the release tree, whose tests run them
# (docs/building.md, "The test suite"). -Og: GCC's level for debugging, every check of the
# sanitizers kept, and cheaper to compile than -O1, whose code the tests do not need; -g1: line
# tables only (stack traces keep file and line). Without the MPI layer: Open MPI's own
# allocations are reported as leaks, and the release pass runs its tests (so the suite passes
# with GRAINS_MPI on and off).
cmake -S . -B build/sanitize -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-Og -g1" \
      -DGRAINS_WERROR=ON -DGRAINS_SANITIZE=ON -DGRAINS_BUILD_BENCHMARKS=OFF \
      -DGRAINS_BUILD_EXAMPLES=OFF -DGRAINS_HEADER_CHECK=OFF -DGRAINS_MPI=OFF
# The tests run two at a time beside a build: OpenMP threads that spin while they wait (libgomp's
# default) take the cores from everything else there; sleeping at once, each wait costs a wake-up
# instead, and no result changes (docs/building.md, "The test suite").
export OMP_WAIT_POLICY=passive
# The sanitizer tree builds from the start at the lowest priority, so that it takes a core only
# where the release build and its tests leave one idle (the tail of each, while their last, longest
# jobs finish), and whatever is left after them.
sanitize_log=build/sanitize/build-output.txt
# Its own process group (job control on for the launch; not setsid: a new session is a new
# scheduler autogroup, in which nice would rank it only against itself), so that a failure below
# stops the whole build with the script.
set -m
nice -n 19 cmake --build build/sanitize -j "$jobs" > "$sanitize_log" 2>&1 &
sanitize_build=$!
set +m
trap 'kill -- "-$sanitize_build" 2>/dev/null || true' EXIT
cmake --build build/release -j "$jobs"

log=build/release/ctest-output.txt
release=0
ctest --test-dir build/release --output-on-failure -j "$jobs" > "$log" 2>&1 || release=$?
cat "$log"
[ "$release" -eq 0 ] || { echo "grains: release tests failed" >&2; exit "$release"; }
sanitize_rc=0
wait "$sanitize_build" || sanitize_rc=$?
if [ "$sanitize_rc" -ne 0 ]; then
  cat "$sanitize_log"
  echo "grains: the sanitizer build failed ($sanitize_log)" >&2
  exit "$sanitize_rc"
fi
tail -n 1 "$sanitize_log"

# The release run's test times order the sanitizer run: the longest start first.
mkdir -p build/sanitize/Testing/Temporary
cp build/release/Testing/Temporary/CTestCostData.txt build/sanitize/Testing/Temporary/ 2>/dev/null || true
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir build/sanitize --output-on-failure -j "$jobs" -LE "build|slow"
echo "grains: all tests passed (release and ASan+UBSan)"

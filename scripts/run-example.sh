#!/usr/bin/env bash
# Builds the bundled triplet-packing example (Release) and runs its default scene: a real but
# smaller packing than the paper's, which it describes when it starts. Extra arguments go to the
# example (try --help, or --paper for the full 3000-triplet scene). Output: out/triplet_packing/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DGRAINS_WERROR=ON >/dev/null
cmake --build build/release --target triplet_packing
mkdir -p out
# The demo's folder is its own: a new run replaces the last one's outputs (--overwrite), a
# --resume continues it.
overwrite=--overwrite
for arg in "$@"; do [ "$arg" = --resume ] && overwrite=; done
build/release/examples/triplet_packing/triplet_packing --out out/triplet_packing $overwrite "$@"
if /usr/bin/python3 -c 'import matplotlib, numpy' 2>/dev/null; then
  /usr/bin/python3 examples/triplet_packing/plot_figures.py out/triplet_packing
fi

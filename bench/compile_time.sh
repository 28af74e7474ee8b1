#!/usr/bin/env bash
# The compile time of three units against an Eigen-only one (docs/building.md, "Compile time"):
#
#   bench/compile_time.sh [ROUNDS] [-- COMPILER FLAGS...]
#
# Each unit is compiled ROUNDS times (default 3), the units alternated round by round so that the
# machine's load falls on all alike; printed per unit: the smallest user + system CPU time of its
# rounds and its ratio to the Eigen-only unit's. The flags default to the README's build command
# (-std=c++20 -O2 -march=native). The units:
#   eigen      #include <Eigen/Dense> and an empty main
#   free_fall  Simulation<Sphere, Gravity>: one sphere, 1000 steps
#   readme     the README's first program (its first C++ block)
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
rounds=3
if [[ $# -gt 0 && $1 != -- ]]; then rounds=$1; shift; fi
flags=(-std=c++20 -O2 -march=native)
if [[ $# -gt 0 && $1 == -- ]]; then shift; flags=("$@"); fi
[[ $rounds =~ ^[1-9][0-9]*$ ]] || { echo "compile_time.sh: ROUNDS must be a positive integer, not '$rounds'" >&2; exit 2; }
cxx=${CXX:-g++}
eigen=${EIGEN_INCLUDE:-/usr/include/eigen3}
[[ -f $eigen/Eigen/Dense ]] || { echo "compile_time.sh: no Eigen under $eigen; set EIGEN_INCLUDE" >&2; exit 2; }

dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
printf '#include <Eigen/Dense>\nint main() {}\n' > "$dir/eigen.cpp"
cat > "$dir/free_fall.cpp" <<'EOF'
#include <cstdio>
#include <grains/boundary/gravity.hpp>
#include <grains/particle/sphere.hpp>
#include <grains/simulation.hpp>
int main() {  // one sphere falls for 1000 steps
  grains::Simulation<grains::Sphere, grains::Gravity> sim{grains::Gravity{{0, 0, -9.81}}};
  sim.add_particle(grains::Sphere{1e-3, 2500}, Eigen::Vector3d(0, 0, 1));
  sim.set_time_step(1e-4);
  sim.initialize();
  sim.run(1000);
  std::printf("z = %g m\n", sim.bodies().position(0).z());
}
EOF
awk '/^```cpp/ { f = 1; next } /^```/ { if (f) exit } f' "$top/README.md" > "$dir/readme.cpp"

units=(eigen free_fall readme)
declare -A best
for ((r = 0; r < rounds; ++r)); do
  for u in "${units[@]}"; do
    t=$( { /usr/bin/time -f "%U %S" "$cxx" "${flags[@]}" -I "$top/include" -I "$eigen" \
             -c "$dir/$u.cpp" -o "$dir/$u.o"; } 2>&1 | tail -1 | awk '{ print $1 + $2 }')
    if [[ -z ${best[$u]:-} ]] || awk -v a="$t" -v b="${best[$u]}" 'BEGIN { exit !(a < b) }'; then
      best[$u]=$t
    fi
  done
done
echo "$cxx ${flags[*]}, best of $rounds rounds (user + system CPU):"
for u in "${units[@]}"; do
  awk -v u="$u" -v t="${best[$u]}" -v e="${best[eigen]}" \
    'BEGIN { printf "  %-10s %6.2f s  %5.2fx\n", u, t, t / e }'
done

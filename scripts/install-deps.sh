#!/usr/bin/env bash
# Installs the Debian 12 packages grains' build, tests, examples and plots need, if any is missing.
# Non-interactive; needs root (or sudo) only when something is missing.
set -euo pipefail
packages=(g++ cmake ninja-build libeigen3-dev catch2 libbenchmark-dev libboost-dev
          python3 python3-numpy python3-matplotlib libcli11-dev clang-format-14
          libopenmpi-dev openmpi-bin)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "grains: installing missing Debian packages: ${missing[*]}"
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -q
$sudo apt-get install -y -q --no-install-recommends "${missing[@]}"

#!/usr/bin/env bash
# Fails, naming the files, when a tracked C++ source differs from what clang-format-14 makes of it
# with the repository's .clang-format. Fix with: scripts/check-format.sh --fix
set -euo pipefail
cd "$(dirname "$0")/.."
format=clang-format-14
command -v "$format" >/dev/null || { echo "check-format: $format not found (Debian: clang-format-14)" >&2; exit 2; }
mapfile -t files < <(git ls-files '*.hpp' '*.cpp' '*.h')
if [ "${1:-}" = --fix ]; then
  "$format" -i "${files[@]}"
  exit 0
fi
# One clang-format per batch of files, the batches on every core (one process per file spends
# most of its time starting). Each difference is reported as "FILE:LINE:COL: error: ...".
out=$(printf '%s\0' "${files[@]}" |
      xargs -0 -P "$(nproc)" -n 32 "$format" --dry-run --Werror 2>&1 >/dev/null || true)
mapfile -t bad < <(sed -n 's/^\(.*\):[0-9][0-9]*:[0-9][0-9]*: error: .*/\1/p' <<<"$out" | sort -u)
if [ ${#bad[@]} -gt 0 ]; then
  echo "check-format: ${#bad[@]} file(s) differ from clang-format-14 (run scripts/check-format.sh --fix):" >&2
  printf '  %s\n' "${bad[@]}" >&2
  exit 1
fi
if grep -q . <<<"$out"; then  # clang-format failed without naming a difference (a file it cannot read)
  echo "check-format: clang-format-14 failed:" >&2
  echo "$out" >&2
  exit 1
fi
echo "check-format: ${#files[@]} files formatted"

#!/bin/sh
# Compiler launcher of the -fsyntax-only checks (bench/CMakeLists.txt): runs the compile command
# it is given and, when it succeeds, creates the object file named after -o, which -fsyntax-only
# does not write, so that the build tool sees the check done.
out=
prev=
for arg in "$@"; do
  [ "$prev" = -o ] && out=$arg
  prev=$arg
done
"$@" || exit
[ -z "$out" ] || [ -e "$out" ] || : > "$out"

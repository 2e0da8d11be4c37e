#!/usr/bin/env bash
# Builds and runs the C11 reference of the tick (benches/c/tick.c) for f64
# and f32 with gcc -O3, printing medians in the criterion benches' names.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
out="${TMPDIR:-/tmp}/safb-c-bench"
mkdir -p "$out"
gcc --version | head -1
for real in double float; do
    gcc -std=c11 -O3 -Wall -DREAL="$real" "$here/tick.c" -o "$out/tick_$real" -lm
    "$out/tick_$real"
done

#!/usr/bin/env bash
# Builds and runs the C11 reference of the tick (benches/c/tick.c) for f64
# and f32 with gcc -O3, printing medians in the criterion benches' names.
#   benches/c/run.sh [BENCH...]   only these: controller derivative rk4_step tick sim_10s
#   benches/c/run.sh --old        the first version, tick_old.c (all five; see BENCHMARKS.md)
# safb and the C in one run, as ratios: python3 benches/compare.py.
# The C's trajectories against safb's: python3 benches/c/check.py.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
out="${TMPDIR:-/tmp}/safb-c-bench"
mkdir -p "$out"
src="$here/tick.c"
if [[ "${1:-}" == "--old" ]]; then src="$here/tick_old.c"; shift; fi
gcc --version | head -1
for real in double float; do
    gcc -std=c11 -O3 -Wall -DREAL="$real" "$src" -o "$out/tick_$real" -lm
    "$out/tick_$real" "$@"
done

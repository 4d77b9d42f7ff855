#!/usr/bin/env bash
# Wall time of one wear window as an ensemble against one long window, on this machine: N
# members of 1/N of the window run J at a time on 1 thread each, against one member of the
# whole window on J threads. Both are timed over STEPS time steps of their own start (members
# side by side, J processes at once), and scaled to their windows:
#   ensemble wall = ceil(N / J) x member window steps / member rate
#   single wall   = full window steps / rate on J threads
# Run it on an idle machine (the ratio is a statement about this machine's cores).
#
# Usage: bash bench/ensemble_wall.sh WEARSTEP MEMBER_START.h5 FULL_START.h5 [N=4] [J=2] [STEPS=10000]
# (MEMBER_START: a fork with the members' time.window_revolutions; FULL_START: the window's.)
set -euo pipefail
bin=$1 member=$2 full=$3 n=${4:-4} j=${5:-2} steps=${6:-10000}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
window_steps() { "$bin" inspect --json "$1" | sed -n 's/.*"steps_total": \([0-9]*\).*/\1/p' | head -1; }
t0=$(date +%s.%N)
for ((k = 0; k < j; k++)); do
  "$bin" flow "$member" -o "$out/m$k.h5" --force --quiet --threads 1 --max-steps "$steps" >"$out/m$k.log" &
done
wait
t1=$(date +%s.%N)
"$bin" flow "$full" -o "$out/full.h5" --force --quiet --threads "$j" --max-steps "$steps" >"$out/full.log"
t2=$(date +%s.%N)
# The window lengths, from the partial windows just written (a start has not fixed its own yet).
ms=$(window_steps "$out/m0.h5") fs=$(window_steps "$out/full.h5")
awk -v a="$t0" -v b="$t1" -v c="$t2" -v s="$steps" -v ms="$ms" -v fs="$fs" -v n="$n" -v j="$j" 'BEGIN {
  waves = int((n + j - 1) / j)
  ens = waves * ms * (b - a) / s
  one = fs * (c - b) / s
  printf "members: %d x %d steps, %d at a time on 1 thread each: %.1f s per %d steps -> %.0f s per window\n", n, ms, j, b - a, s, ens
  printf "single:  %d steps on %d threads: %.1f s per %d steps -> %.0f s per window\n", fs, j, c - b, s, one
  printf "ensemble / single wall time: %.3f\n", ens / one
}'

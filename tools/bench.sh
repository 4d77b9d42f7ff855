#!/usr/bin/env bash
# Engine benchmark: particle-steps and contacts per second for the mini case and case 3
# (spheres) at 1 and 2 threads, all in one run on this machine, with the 2-thread speed-up.
#
# Each case gets a bench start state (settled for BENCH_SETTLE_S, blade turned
# BENCH_WARMUP_REV), made once and kept in BENCH_DIR; then `step --max-steps BENCH_STEPS` is
# timed from it at each thread count (the time loop alone, no setup or I/O).
#
# Usage: bash tools/bench.sh            (BENCH_CASES="mini case3" BENCH_STEPS=3000 by default)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=build/wearstep
dir=${BENCH_DIR:-checkpoints/bench}
cases=${BENCH_CASES:-"mini case3"}
steps=${BENCH_STEPS:-3000}
settle=${BENCH_SETTLE_S:-0.15}
warmup=${BENCH_WARMUP_REV:-0.1}
threads=${BENCH_THREADS:-"1 2"}
[ -x "$bin" ] || { echo "build first: bash tools/setup.sh" >&2; exit 1; }
mkdir -p "$dir"

results=()
for c in $cases; do
  start="$dir/$c-start.h5"
  if [ ! -f "$start" ]; then
    echo "== $c: making the bench start state (settle ${settle} s, warm-up ${warmup} rev)" >&2
    "$bin" init "cases/$c.ini" -o "$start" --set time.settle_s="$settle" --set time.warmup_revolutions="$warmup" --quiet
  fi
  n=$("$bin" inspect "$start" --json | sed -n 's/^  "particles": \([0-9]*\),$/\1/p')
  for t in $threads; do
    out=$("$bin" step "$start" -o "$dir/$c-t$t.h5" --force --quiet --threads "$t" --max-steps "$steps")
    ps=$(echo "$out" | sed -n 's/.* \([0-9.]*\) M particle-steps\/s.*/\1/p')
    cs=$(echo "$out" | sed -n 's/.* \([0-9.]*\) M contacts\/s.*/\1/p')
    cpp=$(echo "$out" | sed -n 's/.*(\([0-9.e+-]*\) contacts per particle-step).*/\1/p')
    mem=$(echo "$out" | sed -n 's/.*peak memory \([0-9.]*\) MiB.*/\1/p')
    results+=("$c $n $t $ps $cs $cpp $mem")
  done
done

echo
echo "wearstep engine benchmark, $(date -u +%Y-%m-%dT%H:%MZ), $(nproc) cores, ${steps} time steps per run"
printf '%-6s %9s %3s %14s %12s %10s %12s %14s %9s\n' case particles thr "M p-steps/s" "M contacts/s" "ns/contact" "contacts/p-s" "bytes/particle" speed-up
declare -A one
for r in "${results[@]}"; do
  read -r c n t ps cs cpp mem <<<"$r"
  [ "$t" = 1 ] && one[$c]=$ps
  ns=$(awk -v cs="$cs" -v t="$t" 'BEGIN{ if (cs > 0) printf "%.1f", 1000.0 * t / cs; else print "-" }')
  bpp=$(awk -v m="$mem" -v n="$n" 'BEGIN{ printf "%.0f", m * 1048576 / n }')
  sp=$(awk -v a="${one[$c]:-0}" -v b="$ps" 'BEGIN{ if (a > 0) printf "%.2f", b / a; else print "-" }')
  printf '%-6s %9s %3s %14s %12s %10s %12s %14s %9s\n' "$c" "$n" "$t" "$ps" "$cs" "$ns" "$cpp" "$bpp" "$sp"
done
echo "(ns/contact: thread-seconds per contact evaluated; bytes/particle: peak resident memory of the"
echo " whole process, blade mesh and I/O buffers included, over the particle count)"

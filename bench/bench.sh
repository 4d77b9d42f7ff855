#!/usr/bin/env bash
# Engine benchmark: particle-steps and contacts per second for the mini case and case 3, with
# spheres and with super-quadrics, at 1 and 2 threads, all in one run on this machine, with the
# 2-thread speed-up, the super-quadric/sphere cost ratio and (where LIGGGHTS is installed) the
# ratio to LIGGGHTS on the same scene, measured in the same run.
#
# Each case gets a bench start state (settled for BENCH_SETTLE_S, blade turned
# BENCH_WARMUP_REV), made once and kept in BENCH_DIR; then `step --max-steps BENCH_STEPS` is
# timed from it at each thread count (the time loop alone, no setup or I/O). Super-quadric
# starts are cheaper to make: the first BENCH_SQ_PROXY_S of the settle runs with bounding
# spheres (time.proxy_settle_s), then the blade turns BENCH_SQ_WARMUP_REV (0.12); a full
# super-quadric settle of case 3 would take over an hour here. BENCH_SQ_STEPS (default
# BENCH_STEPS / 6) time steps are timed for super-quadric cases.
#
# Case names: a file cases/NAME.ini, or NAME-sphere / NAME-sq for cases/NAME.ini with
# particles.shape forced to sphere / superquadric.
#
# Usage: bash bench/bench.sh
#   BENCH_CASES="mini mini-sq case3-sphere case3"  BENCH_STEPS=3000  BENCH_THREADS="1 2"
#   (any thread counts up to the core count, e.g. "1 2 4 8 16": speed-up and parallel efficiency
#   against 1 thread; more threads than cores are refused unless BENCH_OVERSUBSCRIBE=1)
#   BENCH_LIGGGHTS="mini case3-sphere"   (cases also run with LIGGGHTS; "" to skip)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=build/wearstep
dir=${BENCH_DIR:-checkpoints/bench}
cases=${BENCH_CASES:-"mini mini-sq case3-sphere case3"}
steps=${BENCH_STEPS:-3000}
settle=${BENCH_SETTLE_S:-0.15}
warmup=${BENCH_WARMUP_REV:-0.1}
threads=${BENCH_THREADS:-"1 2"}
sq_proxy=${BENCH_SQ_PROXY_S:-0.13}
sq_warmup=${BENCH_SQ_WARMUP_REV:-0.12}
sq_steps=${BENCH_SQ_STEPS:-$((steps / 6))}
liggghts_cases=${BENCH_LIGGGHTS-"mini case3-sphere"}
[ -x "$bin" ] || { echo "build first: bash tools/setup.sh" >&2; exit 1; }
# More threads than cores time the operating system's scheduler, not the engine's scaling.
for t in $threads; do
  if [ "$t" -gt "$(nproc)" ] && [ "${BENCH_OVERSUBSCRIBE:-0}" != 1 ]; then
    echo "bench: BENCH_THREADS has $t threads but this machine has $(nproc) cores: a scaling figure needs" \
         "a machine with that many (BENCH_OVERSUBSCRIBE=1 runs it anyway)" >&2
    exit 2
  fi
done
mkdir -p "$dir"

# case file and --set arguments of a bench case name
case_args() {
  local c=$1
  if [ -f "cases/$c.ini" ]; then echo "cases/$c.ini"
  elif [ "${c%-sphere}" != "$c" ] && [ -f "cases/${c%-sphere}.ini" ]; then echo "cases/${c%-sphere}.ini --set particles.shape=sphere"
  elif [ "${c%-sq}" != "$c" ] && [ -f "cases/${c%-sq}.ini" ]; then echo "cases/${c%-sq}.ini --set particles.shape=superquadric"
  else echo "no case file for bench case '$c'" >&2; exit 1; fi
}
# true when the bench case runs super-quadrics
is_sq() {
  local args
  args=$(case_args "$1")
  case "$args" in
    *shape=superquadric*) return 0 ;;
    *shape=sphere*) return 1 ;;
  esac
  grep -Eq '^[[:space:]]*shape[[:space:]]*=[[:space:]]*superquadric' "${args%% *}"
}
json_field() { sed -n "s/.*\"$1\": \([-0-9.e+]*\).*/\1/p" | head -1; }

results=()
for c in $cases; do
  start="$dir/$c-start.h5"
  c_steps=$steps
  if is_sq "$c"; then c_steps=$sq_steps; fi
  if [ ! -f "$start" ]; then
    if is_sq "$c"; then
      echo "== $c: making the bench start state (settle ${settle} s, the first ${sq_proxy} s as bounding spheres, warm-up ${sq_warmup} rev)" >&2
      # shellcheck disable=SC2046
      "$bin" init $(case_args "$c") -o "$start" --set time.settle_s="$settle" --set time.proxy_settle_s="$sq_proxy" \
        --set time.warmup_revolutions="$sq_warmup" --quiet
    else
      echo "== $c: making the bench start state (settle ${settle} s, warm-up ${warmup} rev)" >&2
      # shellcheck disable=SC2046
      "$bin" init $(case_args "$c") -o "$start" --set time.settle_s="$settle" --set time.warmup_revolutions="$warmup" --quiet
    fi
  fi
  n=$("$bin" inspect "$start" --json | sed -n 's/^  "particles": \([0-9]*\),$/\1/p')
  for t in $threads; do
    out=$("$bin" step "$start" -o "$dir/$c-t$t.h5" --force --quiet --threads "$t" --max-steps "$c_steps")
    ps=$(echo "$out" | sed -n 's/.* \([0-9.]*\) M particle-steps\/s.*/\1/p')
    cs=$(echo "$out" | sed -n 's/.* \([0-9.]*\) M contacts\/s.*/\1/p')
    cpp=$(echo "$out" | sed -n 's/.*(\([0-9.e+-]*\) contacts per particle-step).*/\1/p')
    mem=$(echo "$out" | sed -n 's/.*peak memory \([0-9.]*\) MiB.*/\1/p')
    js=$("$bin" inspect "$dir/$c-t$t.h5" --json | grep '"shape_contacts"')
    it=$(echo "$js" | json_field mean_iterations)
    fb=$(echo "$js" | json_field fallback_rate)
    fl=$(echo "$js" | json_field failure_rate)
    results+=("$c $n $t $ps $cs $cpp $mem $it $fb $fl")
  done
done

lig=()
if [ -n "$liggghts_cases" ]; then
  for c in $liggghts_cases; do
    # shellcheck disable=SC2046
    set -- $(case_args "$c")
    if line=$(bash bench/liggghts/bench_liggghts.sh "$1" "$steps" 2>"$dir/liggghts-$c.err" | grep '^liggghts '); then
      while read -r _ _ ln lp lps _; do lig+=("$c $ln $lp $lps"); done <<<"$line"
    else
      echo "(LIGGGHTS not run for $c: see $dir/liggghts-$c.err)" >&2
    fi
  done
fi

echo
echo "wearstep engine benchmark, $(date -u +%Y-%m-%dT%H:%MZ), $(nproc) cores, ${steps} time steps per run (super-quadrics: ${sq_steps})"
printf '%-13s %9s %3s %12s %12s %10s %12s %9s %8s %6s %9s %10s %9s\n' case particles thr "M p-steps/s" "M contacts/s" \
  "ns/contact" "contacts/p-s" "bytes/p" speed-up effic "SQ iters" "fallback" "failed"
declare -A one rate
for r in "${results[@]}"; do
  read -r c n t ps cs cpp mem it fb fl <<<"$r"
  [ "$t" = 1 ] && one[$c]=$ps
  rate[$c-$t]=$ps
  ns=$(awk -v cs="$cs" -v t="$t" 'BEGIN{ if (cs > 0) printf "%.1f", 1000.0 * t / cs; else print "-" }')
  bpp=$(awk -v m="$mem" -v n="$n" 'BEGIN{ printf "%.0f", m * 1048576 / n }')
  sp=$(awk -v a="${one[$c]:-0}" -v b="$ps" 'BEGIN{ if (a > 0) printf "%.2f", b / a; else print "-" }')
  eff=$(awk -v a="${one[$c]:-0}" -v b="$ps" -v t="$t" 'BEGIN{ if (a > 0) printf "%.2f", b / a / t; else print "-" }')
  printf '%-13s %9s %3s %12s %12s %10s %12s %9s %8s %6s %9s %10s %9s\n' "$c" "$n" "$t" "$ps" "$cs" "$ns" "$cpp" "$bpp" "$sp" \
    "$eff" "${it:--}" "${fb:--}" "${fl:--}"
done
echo "(speed-up: against 1 thread of the same case; effic: parallel efficiency, speed-up / threads;"
echo " ns/contact: thread-seconds per contact evaluated; bytes/p: peak resident memory of the whole"
echo " process, blade mesh and I/O buffers included, over the particle count; SQ iters: Newton"
echo " iterations per super-quadric search; fallback, failed: their rates)"
# Super-quadric cost per particle-step relative to spheres, same scene and thread count.
for r in "${results[@]}"; do
  read -r c _ t ps _ <<<"$r"
  for sph in "${c%-sq}" "${c}-sphere"; do
    [ "$sph" != "$c" ] || continue
    if [ -n "${rate[$sph-$t]:-}" ]; then
      awk -v a="${rate[$sph-$t]}" -v b="$ps" -v c="$c" -v s="$sph" -v t="$t" \
        'BEGIN{ if (b > 0) printf "cost per particle-step, %s / %s at %s thread(s): %.2f x\n", c, s, t, a / b }'
    fi
  done
done
if [ ${#lig[@]} -gt 0 ]; then
  echo
  printf '%-13s %9s %6s %16s %18s\n' case particles procs "LIGGGHTS M p-s/s" "wearstep/LIGGGHTS"
  for l in "${lig[@]}"; do
    read -r c ln lp lps <<<"$l"
    ws=${rate[$c-$lp]:-}
    ratio=$(awk -v a="${ws:-0}" -v b="$lps" 'BEGIN{ if (a > 0 && b > 0) printf "%.2f", a / b; else print "-" }')
    printf '%-13s %9s %6s %16s %18s\n' "$c" "$ln" "$lp" "$lps" "$ratio"
  done
  echo "(same scene, sizes, contact parameters, time step and step count; LIGGGHTS' own loop time)"
fi

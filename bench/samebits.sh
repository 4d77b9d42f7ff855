#!/usr/bin/env bash
# Same-bits check of two wearstep binaries: each runs the same scenes (spheres full and half
# bowl, super-quadrics; init, part of a window, a whole window with erosion; 1 and 2 threads)
# and every state group of the two outputs must be equal (h5diff, provenance excluded).
# Start states are made once by the reference binary and kept in $SAMEBITS_DIR. Where the two
# binaries write different format versions, the reference's outputs are converted by the new
# binary before they are compared.
#
# Usage: bash bench/samebits.sh REF_BIN NEW_BIN
#   SAMEBITS_DIR (default /tmp/wearstep-samebits), SAMEBITS_SCENES (default: all)
set -euo pipefail
ref=$1 new=$2
here=$(cd "$(dirname "$0")/.." && pwd)
dir=${SAMEBITS_DIR:-/tmp/wearstep-samebits}
mkdir -p "$dir"
tiny=$here/tests/cases/tiny.ini
mini=$here/cases/mini.ini
groups=(particles contacts blade tally run series wear contact_stats)
fail=0
compare() {  # A B label
  local g bad=()
  for g in "${groups[@]}"; do
    h5ls "$1/$g" >/dev/null 2>&1 || continue
    # (h5diff exits 0 on objects it cannot compare, such as arrays of other sizes: look for that too)
    if ! out=$(h5diff -c "$1" "$2" "/$g" "/$g" 2>&1) || grep -v "is an empty dataset" <<<"$out" | grep -qi "not comparable"; then bad+=("$g"); fi
  done
  if [ ${#bad[@]} -eq 0 ]; then echo "same   $3"; else echo "DIFFER $3: ${bad[*]}"; fail=1; fi
}
# Start states (reference binary, once).
sq_set=(--set particles.shape=superquadric --set particles.count=150 --set time.settle_s=0.03)
start() {  # name, then the init arguments
  local name=$1; shift
  [ -f "$dir/$name.h5" ] || "$ref" init "$@" -o "$dir/$name.h5" --quiet --threads 2 >/dev/null
}
start mini-0 "$mini" --set time.settle_s=0.1 --set time.warmup_revolutions=0.05
start tiny-sq-0 "$tiny" "${sq_set[@]}"
[ -f "$dir/mini-half-0.h5" ] || "$ref" fork "$dir/mini-0.h5" -o "$dir/mini-half-0.h5" --set bowl.symmetry=half
for bin in ref new; do
  b=${!bin}
  o=$dir/out-$bin
  rm -rf "$o"; mkdir -p "$o"
  # init (the settle runs the engine), spheres and super-quadrics
  "$b" init "$tiny" -o "$o/init-sphere.h5" --quiet --threads 2 >/dev/null
  "$b" init "$tiny" "${sq_set[@]}" -o "$o/init-sq.h5" --quiet --threads 1 >/dev/null
  for t in 1 2; do
    "$b" step "$dir/mini-0.h5" -o "$o/mini-$t.h5" --until 0.01 --quiet --threads "$t" >/dev/null
    "$b" step "$dir/mini-half-0.h5" -o "$o/mini-half-$t.h5" --until 0.01 --quiet --threads "$t" >/dev/null
    "$b" step "$dir/tiny-sq-0.h5" -o "$o/tiny-sq-$t.h5" --until 0.3 --quiet --threads "$t" >/dev/null
  done
  # whole windows with erosion
  "$b" step "$o/init-sphere.h5" -o "$o/tiny-win.h5" --quiet --threads 2 >/dev/null
  "$b" step "$dir/tiny-sq-0.h5" -o "$o/tiny-sq-win.h5" --quiet --threads 2 >/dev/null
done
version() { h5dump -a format_version "$1" 2>/dev/null | sed -n 's/^ *(0): *//p'; }
for f in init-sphere init-sq mini-1 mini-2 mini-half-1 mini-half-2 tiny-sq-1 tiny-sq-2 tiny-win tiny-sq-win; do
  a=$dir/out-ref/$f.h5
  if [ "$(version "$a")" != "$(version "$dir/out-new/$f.h5")" ]; then
    # Another format version: the new binary reads the reference's file (converting it) and
    # writes it in its own format (a fork that changes nothing), so meaning is compared.
    "$new" fork "$a" -o "$dir/out-ref/$f.converted.h5" --force >/dev/null
    a=$dir/out-ref/$f.converted.h5
  fi
  compare "$a" "$dir/out-new/$f.h5" "$f"
done
# thread invariance of the new binary
compare "$dir/out-new/mini-1.h5" "$dir/out-new/mini-2.h5" "new: mini 1 vs 2 threads"
compare "$dir/out-new/tiny-sq-1.h5" "$dir/out-new/tiny-sq-2.h5" "new: tiny-sq 1 vs 2 threads"
exit $fail

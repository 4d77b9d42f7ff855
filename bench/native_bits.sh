#!/usr/bin/env bash
# How far a native build (cmake -DWEARSTEP_NATIVE=ON) lands from the portable one after a wear
# window, against the seed noise floor, and whether the native build keeps its own bits for any
# thread count and split:
#   1. START stepped one window by the portable and by the native binary; START forked with
#      --seed 1 and stepped by the portable binary (the noise floor);
#   2. the torque, bed height and worn blade (Hausdorff, `wearstep diff`) of native and of the seed
#      fork, each against the portable window;
#   3. the native binary on the tiny case: 1 thread, 2 threads, and a window split at 0.5,
#      compared by content hash.
#
# Usage: bash bench/native_bits.sh PORTABLE_BIN NATIVE_BIN START.h5 [THREADS=2]
set -euo pipefail
portable=$1 native=$2 start=$3 threads=${4:-2}
here=$(cd "$(dirname "$0")/.." && pwd)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$portable" step "$start" -o "$out/portable.h5" --threads "$threads" --quiet
"$native" step "$start" -o "$out/native.h5" --threads "$threads" --quiet
"$portable" fork "$start" -o "$out/seed-start.h5" --seed 1 --quiet
"$portable" step "$out/seed-start.h5" -o "$out/seed.h5" --threads "$threads" --quiet
measure() {  # name file: torque, bed and Hausdorff against the portable window
  "$portable" inspect --json "$2" >"$out/a.json"
  "$portable" inspect --json "$out/portable.h5" >"$out/p.json"
  "$portable" diff --json "$2" "$out/portable.h5" >"$out/d.json" || true
  /usr/bin/python3 - "$1" "$out/a.json" "$out/p.json" "$out/d.json" <<'PY'
import json, sys
name, a, p, d = sys.argv[1], *[json.load(open(f)) for f in sys.argv[2:]]
tq, tq0 = a["blade"]["mean_torque_N_m"], p["blade"]["mean_torque_N_m"]
bed, bed0 = a["bed_height_m"], p["bed_height_m"]
print("%-28s torque %+.3f%%  bed %+.3f%%  worn blade (Hausdorff) %.2f um  same bits: %s" % (
    name, 100 * (tq - tq0) / abs(tq0), 100 * (bed - bed0) / bed0, d["blade"]["hausdorff_m"] * 1e6,
    a["content_hash"] == p["content_hash"]))
PY
}
measure "native against portable" "$out/native.h5"
measure "seed 1 against portable" "$out/seed.h5"
tiny="$here/tests/cases/tiny.ini"
"$native" init "$tiny" -o "$out/t0.h5" --threads 1 --quiet
"$native" step "$out/t0.h5" -o "$out/t1.h5" --threads 1 --quiet
"$native" step "$out/t0.h5" -o "$out/t2.h5" --threads 2 --quiet
"$native" step "$out/t0.h5" -o "$out/th.h5" --until 0.5 --threads 2 --quiet
"$native" step "$out/th.h5" -o "$out/ts.h5" --threads 1 --quiet
h() { "$native" inspect --json "$1" | sed -n 's/.*"content_hash": "\([0-9a-f]*\)".*/\1/p' | head -1; }
if [ "$(h "$out/t1.h5")" = "$(h "$out/t2.h5")" ] && [ "$(h "$out/t1.h5")" = "$(h "$out/ts.h5")" ]; then
  echo "native build, tiny case: 1 thread, 2 threads and a split window give the same bits"
else
  echo "native build, tiny case: the bits differ between thread counts or splits"; exit 1
fi

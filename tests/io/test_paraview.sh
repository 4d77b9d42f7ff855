#!/bin/bash
# ParaView smoke test of the exports: a tiny run exported in both formats, then ParaView's own
# readers (pvpython, tests/io/paraview_smoke.py): the .pvd collections, the default XDMF reader
# (Xdmf3) and the XDMF2 reader, each with every field and the particle count of the checkpoint.
#
#   tests/io/test_paraview.sh [path/to/wearstep]     (default build/wearstep)
#
# Skips (exit 77, which CTest reports as skipped) when pvpython is not installed; CI installs it
# (tools/setup.sh: paraview, python3-paraview).
set -u
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bin="$(realpath "${1:-build/wearstep}")"
pvpython="${PVPYTHON:-pvpython}"  # override only to test the skip
if ! command -v "$pvpython" >/dev/null 2>&1; then
    echo "skip: $pvpython not found (apt-get install paraview python3-paraview)"
    exit 77
fi
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/run"
if ! { "$bin" init "$here/tests/cases/tiny.ini" -o "$tmp/run/step-000.h5" --quiet --threads 1 \
       && "$bin" step "$tmp/run/step-000.h5" -o "$tmp/run/mid.h5" --until 0.5 --quiet --threads 1 \
       && "$bin" step "$tmp/run/step-000.h5" -o "$tmp/run/step-001.h5" --quiet --threads 1 \
       && "$bin" export "$tmp/run" -o "$tmp/out" --format all --quiet; } >"$tmp/log" 2>&1; then
    echo "FAIL tiny run or export: $(tail -n 3 "$tmp/log")"
    exit 1
fi
# Offscreen: the readers need no display; ParaView may still want to set up rendering.
"$pvpython" --force-offscreen-rendering "$here/tests/io/paraview_smoke.py" "$tmp/out" "$tmp/run" 2>"$tmp/err"
rc=$?
if [ $rc -ne 0 ]; then
    grep -v '^ *[0-9]* *0x' "$tmp/err" | tail -n 20
fi
exit $rc

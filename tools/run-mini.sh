#!/usr/bin/env bash
# The main job on the small default case: step 0, one wear window, and a look at the result.
# Usage: bash tools/run-mini.sh [output directory, default checkpoints/mini]
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-checkpoints/mini}
mkdir -p "$dir"
[ -f "$dir/step-000.h5" ] || build/wearstep init cases/mini.ini -o "$dir/step-000.h5"
[ -f "$dir/step-001.h5" ] || build/wearstep step "$dir/step-000.h5" -o "$dir/step-001.h5"
build/wearstep inspect "$dir/step-001.h5"

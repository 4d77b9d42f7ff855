#!/bin/bash
# End-to-end test of workflow/Snakefile on the tiny case (tests/workflow/tiny.yaml):
#  - dry runs (snakemake -n) of both targets, lifespan and sweep, and with the SLURM profile;
#  - a real run of the lifespan (2 windows of 2 members) whose checkpoints pass `wearstep
#    inspect`, pool 2 members and list them in their lineage, and whose figures are PNGs;
#  - resuming: after the first window, only the second runs; a finished workflow has nothing to do;
#  - the one-member variant, which must be the bits of two `wearstep step` calls;
#  - a real run of the sweep: one table row per value.
#
#   tests/workflow/test_workflow.sh [path/to/wearstep]     (default build/wearstep)
#
# Skips (exit 77) when snakemake, or /usr/bin/python3 with h5py and matplotlib, is missing.
set -u
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bin="$(cd "$(dirname "${1:-$here/build/wearstep}")" && pwd)/$(basename "${1:-$here/build/wearstep}")"

if ! command -v snakemake >/dev/null 2>&1; then
    echo "skip: snakemake not found (apt-get install snakemake)"
    exit 77
fi
if ! /usr/bin/python3 -c 'import h5py, matplotlib' >/dev/null 2>&1; then
    echo "skip: /usr/bin/python3 cannot import h5py and matplotlib"
    exit 77
fi
if ! [ -x "$bin" ]; then
    echo "error: wearstep binary '$bin' not found or not executable (give its path as \$1)" >&2
    exit 1
fi

tmp="$(mktemp -d)"
trap '[ -n "${KEEP_TMP:-}" ] || rm -rf "$tmp"' EXIT
pass=0
fail=0
ok() { pass=$((pass + 1)); echo "ok   $1"; }
bad() { fail=$((fail + 1)); echo "FAIL $1"; }
smk() {  # snakemake on the tiny config in $tmp/work: [-n] TARGET [KEY=VALUE ...] (config overrides)
    local dry=()
    if [ "$1" = -n ]; then dry=(-n); shift; fi
    local target="$1"
    shift
    snakemake -s "$here/workflow/Snakefile" --configfile "$here/tests/workflow/tiny.yaml" \
        -d "$tmp/work" -c 2 "${dry[@]}" "$target" --config wearstep="$bin" "$@"
}
out="$tmp/work/results/tiny"

# Dry runs: the jobs each target would run.
for target in lifespan sweep; do
    if smk -n "$target" >"$tmp/dry-$target.txt" 2>&1; then ok "dry run of $target"; else bad "dry run of $target"; cat "$tmp/dry-$target.txt"; fi
done
grep -Eq '^flow +4 ' "$tmp/dry-lifespan.txt" && grep -Eq '^erode +2 ' "$tmp/dry-lifespan.txt" \
    && ok "lifespan: 4 flow jobs and 2 erosions" || { bad "lifespan job counts"; cat "$tmp/dry-lifespan.txt"; }
grep -Eq '^sweep_start +2 ' "$tmp/dry-sweep.txt" && grep -Eq '^erode +3 ' "$tmp/dry-sweep.txt" \
    && ok "sweep: 2 branches, 3 erosions (1 of the lifespan, 1 per branch)" || { bad "sweep job counts"; cat "$tmp/dry-sweep.txt"; }

# The SLURM profile parses and plans the same jobs (a dry run submits nothing).
if snakemake -s "$here/workflow/Snakefile" --configfile "$here/tests/workflow/tiny.yaml" -d "$tmp/work" \
        --profile "$here/workflow/profiles/slurm" -n lifespan --config wearstep="$bin" >"$tmp/dry-slurm.txt" 2>&1 \
        && grep -Eq '^flow +4 ' "$tmp/dry-slurm.txt"; then
    ok "dry run with the SLURM profile"
else
    bad "dry run with the SLURM profile"; cat "$tmp/dry-slurm.txt"
fi

# The lifespan, for real, interrupted after its first window: the rest resumes from there.
if smk results/tiny/lifespan/step-001.h5 >"$tmp/first.txt" 2>&1; then ok "first window"; else bad "first window"; tail -40 "$tmp/first.txt"; fi
smk -n lifespan >"$tmp/resume.txt" 2>&1
if grep -Eq '^erode +1 ' "$tmp/resume.txt" && grep -Eq '^flow +2 ' "$tmp/resume.txt" && ! grep -Eq '^init ' "$tmp/resume.txt"; then
    ok "resuming runs only the second window (2 flows, 1 erosion) and the figures"
else
    bad "resume plan"; cat "$tmp/resume.txt"
fi
if smk lifespan >"$tmp/run.txt" 2>&1; then ok "lifespan run"; else bad "lifespan run"; tail -40 "$tmp/run.txt"; fi
for w in 001 002; do
    f="$out/lifespan/step-$w.h5"
    if "$bin" inspect "$f" --json >"$tmp/inspect-$w.json" 2>&1; then ok "inspect step-$w"; else bad "inspect step-$w"; cat "$tmp/inspect-$w.json"; continue; fi
    /usr/bin/python3 - "$tmp/inspect-$w.json" "$w" <<'PY' && ok "step-$w: 2 members pooled and listed, step index $w" || bad "step-$w contents"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["step"] == int(sys.argv[2]), j["step"]
assert j["statistics"]["members"] == 2, j["statistics"]
assert j["statistics"]["median_relative_error_between_members"] is not None
assert len(j["lineage"]["members"]) == 2, j["lineage"]
assert j["wear"]["erosions"] == int(sys.argv[2])
chain = [c["content_hash"] for c in j["lineage"]["chain"]]
assert len(chain) == len(set(chain)), "an ancestor twice"
assert all(m["content_hash"] in chain for m in j["lineage"]["members"])
PY
done
for png in lifespan profiles maps; do
    f="$out/$png.png"
    if [ -f "$f" ] && [ "$(head -c 4 "$f" | od -An -tx1 | tr -d ' \n')" = "89504e47" ] && [ "$(stat -c %s "$f")" -gt 10000 ]; then
        ok "figure $png.png"
    else
        bad "figure $png.png missing or not a PNG"
    fi
done

# A finished workflow has nothing left to do.
smk -n lifespan >"$tmp/again.txt" 2>&1
grep -q "Nothing to be done" "$tmp/again.txt" && ok "a finished workflow has nothing to do" || { bad "rerun of a finished workflow"; cat "$tmp/again.txt"; }

# One member per window: the same bits as wearstep step, twice.
smk results/one/lifespan/step-002.h5 members=1 out=results/one >"$tmp/one.txt" 2>&1 \
    && ok "one-member run" || { bad "one-member run"; tail -20 "$tmp/one.txt"; }
one="$tmp/work/results/one/lifespan"
"$bin" step "$one/step-000.h5" -o "$tmp/step-001.h5" --quiet >/dev/null 2>&1
"$bin" step "$tmp/step-001.h5" -o "$tmp/step-002.h5" --quiet >/dev/null 2>&1
for w in 001 002; do
    if "$bin" diff "$one/step-$w.h5" "$tmp/step-$w.h5" >"$tmp/diff-$w.txt" 2>&1; then
        ok "one member, step-$w: the bits of step"
    else
        bad "one member, step-$w differs from step"; cat "$tmp/diff-$w.txt"
    fi
done
# ... and pooling 2 members did change something (so the comparison above can fail).
if "$bin" diff "$out/lifespan/step-001.h5" "$one/step-001.h5" >/dev/null 2>&1; then
    bad "2 members gave the bits of 1"
else
    ok "2 members differ from 1"
fi

# The sweep, for real: a table with one row per value.
if smk sweep >"$tmp/sweep.txt" 2>&1; then ok "sweep run"; else bad "sweep run"; tail -40 "$tmp/sweep.txt"; fi
table="$out/sweep/comparison.tsv"
if [ -f "$table" ] && [ "$(wc -l <"$table")" -eq 3 ] && head -1 "$table" | grep -q "^contact.friction" \
    && cut -f1 "$table" | tail -2 | tr '\n' ' ' | grep -q "^0.3 0.5 $"; then
    ok "sweep table: a header and the rows of 0.3 and 0.5"
else
    bad "sweep table"; cat "$table" 2>/dev/null
fi
/usr/bin/python3 - "$table" <<'PY' && ok "sweep rows: 1 window each, volume lost > 0, the same alpha" || bad "sweep row values"
import sys
rows = [l.rstrip("\n").split("\t") for l in open(sys.argv[1])][1:]
assert all(int(r[1]) == 1 for r in rows), rows
assert all(float(r[2]) > 0 for r in rows), rows
assert rows[0][5] == rows[1][5], rows
PY

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]

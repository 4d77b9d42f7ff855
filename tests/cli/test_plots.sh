#!/bin/bash
# End-to-end test of tools/plots.py: a tiny run (init + 2 steps), then every picture subcommand,
# each PNG checked for the PNG signature and a size over 10 kB, the error paths (missing file,
# file that is not a checkpoint, radius beyond the blade, no matplotlib: one line on stderr,
# exit 1), and what the figures show (tests/cli/test_plot_content.py). Builds nothing.
#
#   tests/cli/test_plots.sh [path/to/wearstep]     (default build/wearstep)
#
# Run from the repository root. Skips (exit 77, which CTest reports as skipped) when /usr/bin/python3 lacks h5py or matplotlib.

set -u
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bin="${1:-build/wearstep}"
py="${PLOTS_PYTHON:-/usr/bin/python3}"  # override only to test the skip
plots="$here/tools/plots.py"

if ! [ -x "$py" ] || ! "$py" -c 'import h5py, matplotlib, numpy' >/dev/null 2>&1; then
    echo "skip: $py cannot import h5py, matplotlib and numpy (apt-get install python3-h5py python3-matplotlib)"
    echo "0 passed, 0 failed, 1 skipped"
    exit 77
fi
if ! [ -x "$bin" ]; then
    echo "error: wearstep binary '$bin' not found or not executable (give its path as \$1)" >&2
    echo "0 passed, 1 failed"
    exit 1
fi

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
pass=0
fail=0
ok() { pass=$((pass + 1)); echo "ok   $1"; }
bad() { fail=$((fail + 1)); echo "FAIL $1"; }

# A real PNG: the 8-byte signature 89 50 4E 47 0D 0A 1A 0A and more than 10 kB.
check_png() {
    local f="$1" what="$2" sig size
    if ! [ -f "$f" ]; then bad "$what: $f not written"; return; fi
    sig="$(head -c 8 "$f" | od -An -tx1 | tr -d ' \n')"
    size="$(stat -c %s "$f")"
    if [ "$sig" != "89504e470d0a1a0a" ]; then bad "$what: $f is not a PNG (signature $sig)"
    elif [ "$size" -le 10240 ]; then bad "$what: $f has only $size bytes"
    else ok "$what ($size bytes)"; fi
}

# run NAME COMMAND...: the command must exit 0, then its PNG is checked.
run_plot() {
    local what="$1" png="$2"; shift 2
    if "$py" "$plots" "$@" -o "$png" >"$tmp/$what.out" 2>"$tmp/$what.err"; then
        check_png "$png" "$what"
    else
        bad "$what: exit $? ($(tail -n 1 "$tmp/$what.err"))"
    fi
}

# expect_error NAME ARGS...: exit 1 with exactly one line on stderr, no traceback.
expect_error() {
    local what="$1"; shift
    "$py" "$plots" "$@" >"$tmp/$what.out" 2>"$tmp/$what.err"
    local rc=$? lines
    lines="$(wc -l <"$tmp/$what.err")"
    if [ "$rc" -eq 1 ] && [ "$lines" -eq 1 ] && ! grep -q Traceback "$tmp/$what.err"; then
        ok "$what: exit 1, '$(cat "$tmp/$what.err")'"
    else
        bad "$what: exit $rc, $lines stderr lines: $(head -c 300 "$tmp/$what.err")"
    fi
}

if "$bin" init "$here/tests/cases/tiny.ini" -o "$tmp/s0.h5" --quiet >"$tmp/init.log" 2>&1 \
    && "$bin" run "$tmp/s0.h5" --steps 2 --dir "$tmp" --quiet >"$tmp/run.log" 2>&1 \
    && [ -f "$tmp/step-002.h5" ]; then
    ok "tiny run: s0, step-001, step-002"
else
    bad "tiny run failed: $(tail -n 3 "$tmp/init.log" "$tmp/run.log" 2>/dev/null)"
    echo "$pass passed, $fail failed"
    exit 1
fi

if "$py" "$plots" --help | grep -q profiles && "$py" "$plots" maps --help | grep -q "W/m"; then
    ok "--help names the subcommands and units"
else
    bad "--help"
fi

steps=("$tmp/s0.h5" "$tmp/step-001.h5" "$tmp/step-002.h5")
run_plot profiles "$tmp/profiles.png" profiles "${steps[@]}"
run_plot section "$tmp/section.png" section "${steps[@]}" --radius-mm 3
# The default radius, 0.963 of the bowl radius, lies on the tiny blade too.
run_plot section-default "$tmp/section-default.png" section "${steps[@]}"
run_plot profiles-cut "$tmp/profiles-cut.png" profiles "${steps[@]}" --cut z=1.0
run_plot maps "$tmp/maps.png" maps "$tmp/step-002.h5"
run_plot maps-p99 "$tmp/maps-p99.png" maps "$tmp/step-002.h5" --scale p99
run_plot flow "$tmp/flow.png" flow "$tmp/step-002.h5"
run_plot flow-y0 "$tmp/flow-y0.png" flow "$tmp/step-002.h5" --plane y0
run_plot lifespan-dir "$tmp/lifespan.png" lifespan "$tmp"
run_plot lifespan-files "$tmp/lifespan2.png" lifespan "$tmp/step-001.h5" "$tmp/step-002.h5"

# Error paths.
echo "not a checkpoint" >"$tmp/plain.h5"
"$py" -c 'import h5py, sys; f = h5py.File(sys.argv[1], "w"); f.attrs["format"] = "other"; f.close()' \
    "$tmp/other.h5"
expect_error missing-file maps "$tmp/nope.h5" -o "$tmp/x.png"
expect_error not-hdf5 maps "$tmp/plain.h5" -o "$tmp/x.png"
expect_error wrong-format profiles "$tmp/other.h5" -o "$tmp/x.png"
expect_error lifespan-step0 lifespan "$tmp/s0.h5" -o "$tmp/x.png"
expect_error section-beyond section "${steps[@]}" --radius-mm 65 -o "$tmp/x.png"
if grep -q "beyond the blade" "$tmp/section-beyond.err"; then ok "section: a radius beyond the blade names the blade"; else bad "section: no 'beyond the blade'"; fi
expect_error profiles-no-wear profiles "$tmp/s0.h5" -o "$tmp/x.png"
# A Python without matplotlib (a stand-in package that fails to import): one line naming
# /usr/bin/python3 and the apt packages.
mkdir -p "$tmp/nomatplotlib/matplotlib"
echo 'raise ImportError("stand-in: no matplotlib", name="matplotlib")' >"$tmp/nomatplotlib/matplotlib/__init__.py"
PYTHONPATH="$tmp/nomatplotlib" expect_error no-matplotlib maps "$tmp/step-002.h5" -o "$tmp/x.png"
if grep -q "/usr/bin/python3" "$tmp/no-matplotlib.err" && grep -q "python3-matplotlib" "$tmp/no-matplotlib.err"; then
    ok "missing matplotlib: names /usr/bin/python3 and python3-matplotlib"
else
    bad "missing matplotlib: $(cat "$tmp/no-matplotlib.err")"
fi
PYTHONPATH="$tmp/nomatplotlib" "$py" "$here/tools/study.py" --help >"$tmp/study.out" 2>"$tmp/study.err"
if [ $? -eq 1 ] && [ "$(wc -l <"$tmp/study.err")" -eq 1 ] && grep -q "python3-matplotlib" "$tmp/study.err"; then
    ok "study.py without matplotlib: one line naming the packages"
else
    bad "study.py without matplotlib: $(head -c 300 "$tmp/study.err")"
fi
if [ -e "$tmp/x.png" ]; then bad "an error run wrote a PNG"; else ok "error runs write no PNG"; fi

# What the pictures show (figure contents, not only PNGs).
if "$py" "$here/tests/cli/test_plot_content.py" "$tmp" >"$tmp/content.out" 2>&1; then
    ok "picture contents ($(grep -c '^ok' "$tmp/content.out") checks)"
else
    bad "picture contents: $(grep -v '^ok' "$tmp/content.out" | head -c 600)"
fi

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]

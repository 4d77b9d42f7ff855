#!/bin/bash
# Every test case the Catch2 binary lists must be one CTest entry of the same name: a name that
# CMake splits (a ';') or mangles would otherwise run nothing and count as passed.
#
#   tests/support/test_count.sh path/to/wearstep_tests BUILD_DIR
set -u
bin="$1"
build="$2"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
"$bin" --list-test-names-only | sed '/^$/d' | sort >"$tmp/catch"
# ctest -N: "  Test  #12: name"; the tests that are not Catch2 cases are left out.
ctest --test-dir "$build" -N | sed -n 's/^ *Test *#[0-9]*: //p' | grep -v -x -e plots -e study -e workflow -e test_count -e export_readers -e paraview | sort >"$tmp/ctest"
n_catch=$(wc -l <"$tmp/catch")
n_ctest=$(wc -l <"$tmp/ctest")
echo "Catch2 lists $n_catch test cases; CTest has $n_ctest entries for them"
if [ "$n_catch" -eq 0 ] || ! diff "$tmp/catch" "$tmp/ctest" >"$tmp/diff"; then
  echo "mismatch (< only in Catch2, > only in CTest):"
  cat "$tmp/diff"
  exit 1
fi

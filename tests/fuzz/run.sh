#!/usr/bin/env bash
# Runs every fuzz target for a fixed number of runs from its checked-in corpus, under ASan and
# UBSan (the targets are built with them), with a fixed seed: repeatable, about two minutes on
# two cores. New inputs go to a scratch directory, never into the corpus. A crash, leak or
# timeout leaves <build>/crash-* (leak-*, timeout-*): add it to tests/fuzz/corpus/<target>/ and
# fix the reader. FUZZ_SCALE=10 multiplies the runs for a longer local session.
# Usage: tests/fuzz/run.sh [build-dir]   (default build-fuzz)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build-fuzz}
corpus=$PWD/tests/fuzz/corpus
# Runs per target, from each one's speed: assimp takes milliseconds per mesh, a design CSV
# microseconds.
runs_of() {
  case $1 in mesh) echo 500 ;; design) echo 50000 ;; *) echo 10000 ;; esac
}
rm -f "$build"/crash-* "$build"/leak-* "$build"/timeout-* "$build"/oom-*
for t in config clump mesh design recording pile rig; do
  scratch=$(mktemp -d)
  runs=$(($(runs_of "$t") * ${FUZZ_SCALE:-1}))
  start=$(date +%s)
  if ! (cd "$build" && ASAN_OPTIONS=detect_leaks=1 \
    LSAN_OPTIONS=suppressions=$OLDPWD/tests/fuzz/lsan.supp UBSAN_OPTIONS=print_stacktrace=1 \
    ./fuzz_$t -runs="$runs" -seed=1 -max_len=4096 -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 "$scratch" "$corpus/$t" >"fuzz_$t.log" 2>&1); then
    tail -40 "$build/fuzz_$t.log"
    echo "fuzz_$t failed: add the $build/crash-* (leak-*, timeout-*) input to" \
      "tests/fuzz/corpus/$t and fix the reader"
    exit 1
  fi
  echo "fuzz_$t: $runs runs in $(($(date +%s) - start)) s," \
    "peak $(grep -oE 'peak_rss_mb: *[0-9]+' "$build/fuzz_$t.log" | grep -oE '[0-9]+$') MB"
  rm -rf "$scratch"
done

#!/bin/sh
# Sweep throughput: the same cases run by `cmech sweep --jobs 2`,
# `cmech sweep --jobs 1`, and one by one with `cmech run --set` (a fresh
# process per case, as a naive shell loop would). Prints wall seconds and
# cases per second of each. Usage (after `cargo build --release`):
#   sh tests/benches/sweep_throughput.sh [CASES] [REPEATS]
set -eu
BIN=${BIN:-target/release/cmech}
FILE=mechanisms/parallel_flexure.mech
N=${1:-8}
R=${2:-3}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
now() { date +%s.%N; }
rate() { awk -v n="$N" -v a="$1" -v b="$2" 'BEGIN { printf "%7.2f s  %6.2f cases/s\n", b - a, n / (b - a) }'; }
for r in $(seq "$R"); do
    a=$(now); "$BIN" sweep "$FILE" --set "t=0.2mm..0.4mm:$N" --jobs 2 -o "$OUT/j2" 2>/dev/null; b=$(now)
    printf 'run %s  sweep --jobs 2   ' "$r"; rate "$a" "$b"
    a=$(now); "$BIN" sweep "$FILE" --set "t=0.2mm..0.4mm:$N" --jobs 1 -o "$OUT/j1" 2>/dev/null; b=$(now)
    printf 'run %s  sweep --jobs 1   ' "$r"; rate "$a" "$b"
    a=$(now)
    for t in $(awk -v n="$N" 'BEGIN { for (i = 0; i < n; i++) printf "%.12g\n", 0.2 + 0.2 * i / (n - 1) }'); do
        "$BIN" run "$FILE" --set "t=${t}mm" -o "$OUT/one" 2>/dev/null
    done
    b=$(now)
    printf 'run %s  one by one (run)  ' "$r"; rate "$a" "$b"
done

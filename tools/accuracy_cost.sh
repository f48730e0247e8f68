#!/usr/bin/env bash
# Cost of accuracy requests against the fixed-step ladder at equal true
# error, in instructions (BENCHMARKS.md, "Cost at equal accuracy, in
# instructions").
#
#   tools/accuracy_cost.sh FILE DURATION HREF RUN… [-- STEP_HISTORY_FLAGS…]
#
# RUN as in `examples/step_history.rs` (`acc:REL[,k=…,q=…]`, `fixed:DT` on the
# adaptive grid, `dfix:DT` on the grid `cmech run --dt DT` gives).
# First one native `step_history` run with the reference at HREF gives every
# run's true error and residual evaluations; then every RUN alone (HREF = 0,
# no reference) is counted by cachegrind (`--cache-sim=no`: instructions
# only, the `Ir` callgrind counts too; the whole process, parse and static
# solve included). The lines go to `tools/accuracy_cost.py`:
#
# NOREF=1 skips the native run (its lines from an earlier output).
#
#   tools/accuracy_cost.sh mechanisms/steel_rod.mech 1 5e-5 acc:1e-2 \
#       fixed:0.005 fixed:0.0025 | python3 tools/accuracy_cost.py
set -euo pipefail
cd "$(dirname "$0")/.."
file=$1 dur=$2 href=$3
shift 3
runs=() extra=()
while [[ $# -gt 0 ]]; do
    if [[ $1 == -- ]]; then shift; extra=("$@"); break; fi
    runs+=("$1"); shift
done
[[ -n ${SKIP_BUILD:-} ]] || cargo build --release --quiet --example step_history
# a copy (or BIN=path): a rebuild during the counts must not change the
# binary counted
bin=$(mktemp)
trap 'rm -f "$bin"' EXIT
cp "${BIN:-target/release/examples/step_history}" "$bin"
chmod +x "$bin"
[[ -n ${NOREF:-} ]] || "$bin" "$file" "$dur" "$href" "$dur" "${runs[@]}" "${extra[@]}"
# NOFIXED=1: count the requests only (the fixed ladder's counts from an
# earlier output, e.g. `grep ^count:fixed`)
for r in "${runs[@]}"; do
    [[ -n ${NOFIXED:-} && ( $r == fixed:* || $r == dfix:* ) ]] && continue
    n=$(valgrind --tool=cachegrind --cache-sim=no --cachegrind-out-file=/dev/null \
        "$bin" "$file" "$dur" 0 "$dur" "$r" "${extra[@]}" 2>&1 >/dev/null |
        grep -E '^==[0-9]+== I +refs:' | awk '{gsub(",", "", $4); print $4}')
    echo "count:$r: $n instructions"
done

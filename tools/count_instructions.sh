#!/usr/bin/env bash
# Instructions per time step of `cmech run` on the shipped files, counted by
# callgrind (repeatable on a noisy machine, unlike wall time).
#
#   tools/count_instructions.sh            # build release, count all cases
#   tools/count_instructions.sh rod        # one case: rod | slider | fourbar
#   CMECH_BIN=path/to/cmech tools/count_instructions.sh   # skip the build
#
# Per step = (I(T2) − I(T1)) / ((T2 − T1) / Δt): the start-up (parse, the
# static solve, the first steps' transient) cancels in the difference.
# Cases (issue 12):
#   rod     mechanisms/steel_rod.mech    --dt 1ms, T1 = 0.2 s, T2 = 0.4 s (200 steps)
#   slider  mechanisms/slider_crank.mech shipped 5 ms, T1 = 1 s, T2 = 2 s (200 steps)
#   fourbar mechanisms/four_bar.mech     shipped 5 ms, T1 = 0.5 s, T2 = 1 s (100 steps)
# Output: one line per case with I(T1), I(T2), instructions per step and the
# median wall time of three plain (uncounted) runs to T2 — the whole process;
# criterion's medians of whole simulations are `cargo bench --bench solve`.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ -z "${CMECH_BIN:-}" ]]; then
    cargo build --release --quiet
    CMECH_BIN=target/release/cmech
fi
command -v valgrind >/dev/null || { echo "valgrind not found" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# instructions FILE DT DURATION -> total instructions (Ir) of one run
instructions() {
    local file=$1 dt=$2 dur=$3 log="$work/cg.log"
    valgrind --tool=callgrind --callgrind-out-file="$work/cg.out" \
        "$CMECH_BIN" run "$file" --dt "$dt" --duration "$dur" -o "$work/out" \
        >"$work/run.log" 2>"$log" || { cat "$work/run.log" "$log" >&2; exit 1; }
    grep -E '^==[0-9]+== Collected : ' "$log" | awk '{print $4}'
}

# wall FILE DT DURATION -> median wall time [ms] of three runs
wall() {
    local file=$1 dt=$2 dur=$3 i s e
    for i in 1 2 3; do
        s=$(date +%s%N)
        "$CMECH_BIN" run "$file" --dt "$dt" --duration "$dur" -o "$work/out" >/dev/null 2>&1
        e=$(date +%s%N)
        echo $(((e - s) / 1000000))
    done | sort -n | sed -n 2p
}

# case NAME FILE DT(s) T1(s) T2(s)
case_() {
    local name=$1 file=$2 dt=$3 t1=$4 t2=$5
    local i1 i2
    i1=$(instructions "$file" "$dt" "$t1")
    i2=$(instructions "$file" "$dt" "$t2")
    ms=$(wall "$file" "$dt" "$t2")
    awk -v n="$name" -v f="$file" -v dt="$dt" -v t1="$t1" -v t2="$t2" -v a="$i1" -v b="$i2" -v ms="$ms" 'BEGIN {
        steps = (t2 - t1) / dt
        printf "%-8s %-30s dt=%-7s I(%ss)=%-12d I(%ss)=%-12d per step: %.0f  wall(%ss): %d ms\n", n, f, dt, t1, a, t2, b, (b - a) / steps, t2, ms
    }'
}

want=${1:-all}
[[ $want == all || $want == rod ]] && case_ rod mechanisms/steel_rod.mech 0.001 0.2 0.4
[[ $want == all || $want == slider ]] && case_ slider mechanisms/slider_crank.mech 0.005 1 2
[[ $want == all || $want == fourbar ]] && case_ fourbar mechanisms/four_bar.mech 0.005 0.5 1
exit 0

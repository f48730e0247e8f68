#!/usr/bin/env bash
# The 2-core cost of `cmech advise` in instructions (callgrind: repeatable on
# a noisy machine), against one `cmech run` of the same file.
#
#   tools/count_advise.sh [FILE] [REL]     # default mechanisms/four_bar.mech 1e-2
#   CMECH_BIN=path/to/cmech tools/count_advise.sh   # skip the build
#
# `--fair-sched=yes` hands the threads turns like two equal cores (so the
# dispatch of jobs to threads is the one two cores would see);
# `--separate-threads=yes` counts each thread on its own, and a dump after
# every run (`runner::run_one`) and after each pool (`runner::run_queue`)
# splits each thread's count per run. On two equal idle cores the advice
# takes as long as its busier thread's count while no thread waits (a
# thread waits only for the early combination's gate, when nothing else is
# left to take), plus the main thread's runs after the pool. Output: per
# thread its runs' counts in order and their sum; the critical path; one
# run's count; the ratios.
set -euo pipefail
cd "$(dirname "$0")/.."
file=${1:-mechanisms/four_bar.mech}
rel=${2:-1e-2}
if [[ -z "${CMECH_BIN:-}" ]]; then
    cargo build --release --quiet
    CMECH_BIN=target/release/cmech
fi
command -v valgrind >/dev/null || { echo "valgrind not found" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
valgrind --tool=callgrind --callgrind-out-file="$work/one" \
    "$CMECH_BIN" run "$file" -o "$work/run" >/dev/null 2>"$work/one.log"
one=$(grep -E '^==[0-9]+== Collected : ' "$work/one.log" | awk '{print $4}')
valgrind --tool=callgrind --fair-sched=yes --separate-threads=yes \
    --dump-after='*advise::runner::run_one*' --dump-after='*advise::runner::run_queue*' \
    --callgrind-out-file="$work/adv" \
    "$CMECH_BIN" advise "$file" --accuracy "$rel" --jobs 2 -o "$work/advise" \
    >"$work/advise.log" 2>"$work/adv.log"
total=$(grep -E '^==[0-9]+== Collected : ' "$work/adv.log" | awk '{print $4}')
# part thread summary trigger, in dump order
for f in $(ls "$work" | grep -E '^adv(\.[0-9]+)?-[0-9]+$'); do
    awk '/^part:/{p=$2} /^thread:/{t=$2} /^summary:/{s=$2}
         /^desc: Trigger:/{g=($0 ~ /run_queue/) ? "queue" : (($0 ~ /run_one/) ? "run" : "end")}
         END{print p, t, s, g}' "$work/$f"
done | sort -n | awk -v one="$one" -v total="$total" '
    # per thread: the runs of the (first) pool, then what the main thread
    # does after it (later runs and the writing)
    { if ($2 == 1 && after) post += $3; else { sum[$2] += $3; seq[$2] = seq[$2] sprintf(" %.0f", $3 / 1e6) }
      if ($2 == 1 && $4 == "queue") after = 1 }
    END {
        for (t in sum) { printf "thread %d (pool):%s = %.0f M\n", t, seq[t], sum[t] / 1e6; if (sum[t] > max) max = sum[t] }
        printf "main thread after the pool: %.0f M\n", post / 1e6
        crit = max + post
        printf "total %.0f M (%.2f runs); critical path %.0f M; one run %.0f M; on 2 cores %.2fx one run\n",
            total / 1e6, total / one, crit / 1e6, one / 1e6, crit / one
    }'

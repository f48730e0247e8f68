#!/bin/sh
# Seed both fuzz corpora from the shipped mechanisms and the test fixtures.
# Run from anywhere: `sh fuzz/seed.sh`.
set -e
here=$(cd "$(dirname "$0")" && pwd)
for t in parse check; do
    mkdir -p "$here/corpus/$t"
    for f in "$here"/../mechanisms/*.mech "$here"/../tests/fixtures/*/*.mech; do
        [ -f "$f" ] && cp "$f" "$here/corpus/$t/$(basename "$(dirname "$f")")_$(basename "$f")"
    done
done

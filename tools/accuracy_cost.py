#!/usr/bin/env python3
"""Cost of accuracy requests against fixed steps at equal achieved error.

Reads the output of `cargo run --release --example step_history` (acc: and
fixed: runs of one file against one reference) and prints, per request, the
residual evaluations of the whole request over those of a fixed step that
reaches the same true error (log-log interpolation on the fixed ladder).
"""
import math
import re
import sys

line = re.compile(r"^(acc|fixed|tol):(\S+): true (\S+), (\d+) steps, (\d+) rejected, (\d+) runs, (\d+) evaluations, (\S+) s")
runs = []
for text in sys.stdin:
    m = line.match(text)
    if m:
        kind, spec, err, steps, rej, nruns, ev, wall = m.groups()
        runs.append((kind, spec, float(err), int(steps), int(rej), int(nruns), int(ev), float(wall)))
fixed = sorted((r[2], r[6], r[1]) for r in runs if r[0] == "fixed")


def fixed_cost(err):
    for (e0, c0, _), (e1, c1, _) in zip(fixed, fixed[1:]):
        if e0 <= err <= e1:
            x = math.log(err / e0) / math.log(e1 / e0)
            return c0 * (c1 / c0) ** x, "interpolated"
    # outside the ladder: extrapolate at second order from the nearest end
    e, c, _ = fixed[0] if err < fixed[0][0] else fixed[-1]
    return c * math.sqrt(e / err), "extrapolated (2nd order)"


print("request | true error | runs | evaluations | fixed at equal error | ratio")
for kind, spec, err, steps, rej, nruns, ev, wall in runs:
    if kind == "fixed":
        continue
    c, how = fixed_cost(err)
    print(f"{spec} | {err:.2e} | {nruns} | {ev} | {c:.0f} ({how}) | {ev / c:.2f}")

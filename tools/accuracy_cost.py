#!/usr/bin/env python3
"""Cost of accuracy requests against fixed steps at equal achieved error.

Reads the output of `cargo run --release --example step_history` (acc: and
fixed: runs of one file against one reference), or of
`tools/accuracy_cost.sh` (the same plus `count:RUN: N instructions` lines),
and prints, per request, the residual evaluations (and, when counted, the
instructions) of the whole request over those of a fixed step that reaches
the same true error (log-log interpolation on the fixed ladder): the
`fixed:` ladder (on the adaptive runs' grid) and, when given, the `dfix:`
ladder (on the grid `cmech run --dt` gives, the λ-floor sized for each step).
"""
import math
import re
import sys

line = re.compile(r"^(acc|fixed|dfix|tol):(\S+): true (\S+), (\d+) steps, (\d+) rejected, (\d+) runs, (\d+) evaluations, (\S+) s")
count = re.compile(r"^count:(\S+): (\d+) instructions")
runs = []
instr = {}
for text in sys.stdin:
    m = line.match(text)
    if m:
        kind, spec, err, steps, rej, nruns, ev, wall = m.groups()
        runs.append((kind, spec, float(err), int(steps), int(rej), int(nruns), int(ev), float(wall)))
    m = count.match(text)
    if m:
        instr[m.group(1)] = int(m.group(2))


def ladder(cost, kind="fixed"):
    return sorted((r[2], cost(r)) for r in runs if r[0] == kind and cost(r) is not None)


def fixed_cost(fixed, err):
    for (e0, c0), (e1, c1) in zip(fixed, fixed[1:]):
        if e0 <= err <= e1:
            x = math.log(err / e0) / math.log(e1 / e0)
            return c0 * (c1 / c0) ** x, "interpolated"
    # outside the ladder: extrapolate at second order from the nearest end
    e, c = fixed[0] if err < fixed[0][0] else fixed[-1]
    return c * math.sqrt(e / err), "extrapolated (2nd order)"


by_ev = ladder(lambda r: r[6])
by_in = ladder(lambda r: instr.get(f"{r[0]}:{r[1]}"))
d_in = ladder(lambda r: instr.get(f"{r[0]}:{r[1]}"), "dfix")
for r in runs:
    if r[0] in ("fixed", "dfix"):
        k = f"{r[0]}:{r[1]}"
        extra = f", {instr[k] / 1e9:.3f} G instructions, {instr[k] / r[3] / 1e3:.0f} k/step" if k in instr else ""
        print(f"{r[0]} {r[1]} | {r[2]:.2e} | {r[3]} steps | {r[6]} evaluations{extra}")
head = "request | true error | runs | evaluations | fixed at equal error | ratio | G instructions | fixed at equal error | ratio"
if len(d_in) >= 2:
    head += " | dfix at equal error | ratio"
print(head)
for kind, spec, err, steps, rej, nruns, ev, wall in runs:
    if kind in ("fixed", "dfix"):
        continue
    if len(by_ev) >= 2:
        c, how = fixed_cost(by_ev, err)
        out = f"{spec} | {err:.2e} | {nruns} | {ev} | {c:.0f} ({how}) | {ev / c:.2f}"
    else:
        out = f"{spec} | {err:.2e} | {nruns} | {ev} | | "
    i = instr.get(f"{kind}:{spec}")
    if i is not None and len(by_in) >= 2:
        ci, how = fixed_cost(by_in, err)
        out += f" | {i / 1e9:.3f} | {ci / 1e9:.3f} ({how}) | **{i / ci:.2f}**"
    elif i is not None:
        out += f" | {i / 1e9:.3f} | | "
    if i is not None and len(d_in) >= 2:
        ci, how = fixed_cost(d_in, err)
        out += f" | {ci / 1e9:.3f} ({how}) | **{i / ci:.2f}**"
    print(out)

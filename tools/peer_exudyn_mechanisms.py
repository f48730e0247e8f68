#!/usr/bin/env python3
"""Peer comparison on the paper's slider-crank and four-bar (issue 12): Exudyn against cmech.

Run through `python3 tools/peer_exudyn.py --case slider|fourbar` (this module
has no command line of its own). Builds `mechanisms/slider_crank.mech` / `mechanisms/four_bar.mech`
in Exudyn (`pip install exudyn`, 1.13.6):

- flexible links: `ObjectBeamGeometricallyExact2D` 2-node elements on
  `NodeRigidBody2D` (EA = E*A, kappa*G*A with cmech's kappa = 9/10 of a solid
  circle, G = E / (2 (1 + nu)), EI, rho*A, rho*I);
- rigid links (the four-bar's crank and rocker): `ObjectRigidBody2D` on a node
  at the centre of mass, m = rho*A*L, J = rho*A*L^3/12 + rho*I*L (cmech's rigid
  link is a rigid beam of its section, rotary inertia on);
- pins: `ObjectJointRevolute2D` between position markers; the ground pivot
  of a flexible link and the slider (y = 0 of the conrod's end, massless,
  frictionless) as `ObjectConnectorCoordinate`s to ground;
- the input torque M(t) of the file as a `LoadCoordinate` on the crank's
  rotation coordinate (a symbolic load user function: evaluated in C++, no
  Python call during the solve);
- no gravity (neither file has it); at rest and straight at t = 0;
- Exudyn's solver: trapezoidal (`TrapezoidalIndex2`, the slider-crank file's
  newmark(1/2, 1/2)) or generalized-alpha rho_inf = 0.8 (the four-bar file's),
  modified Newton at relative tolerance 1e-6: at its default 1e-8 the Newton
  stalls on these axially stiff links (55-260 iterations per step) and the
  answer is wrong (the four-bar's crank angle at t = 0.1 s off by ≈ 1 %).

Exudyn's beam is always extensible and has rotary inertia; the shipped files
model the flexible links inextensible without rotary inertia (the paper's
eq. 18). So cmech runs a variant of the file with `extensible = on` and
`rotary_inertia = on` on those links (written to target/peer/), the same
physical model as Exudyn's. Both are Timoshenko (shear-deformable).

Exudyn's SolveDynamic is timed alone (not the model build, Assemble or
Python), cmech's whole process (`cmech run`: parse, solve, every output),
the fastest of `--repeat` runs each. Error of a run: max over t of
|probe - reference| / max |reference| for the
crank angle and the slider.x (slider-crank) or the coupler's mid deflection
(four-bar; t <= 0.9 s as in BENCHMARKS "Speed/accuracy", before the motion
after the snap-through loses its memory of the start), against a converged
cmech run (energy-momentum, small step, many intervals; cached in
target/peer/). `--check` also runs a converged Exudyn model and prints its
distance from that reference. The ratios printed last: Exudyn's CPU time
over cmech's at equal or better accuracy, both as the cheapest Exudyn run
at most as wrong as cmech's and interpolated (log-log) on Exudyn's
error-vs-CPU Pareto front.
"""

import math
import os
import re
import sys
import time

import peer_exudyn as pe

KAPPA_CIRCLE = 0.9


def circle(d):
    return math.pi * d * d / 4.0, math.pi * d**4 / 64.0


def beam_props(e, nu, rho, d):
    a, i = circle(d)
    g = e / (2.0 * (1.0 + nu))
    return dict(massPerLength=rho * a, crossSectionInertia=rho * i, bendingStiffness=e * i,
                axialStiffness=e * a, shearStiffness=KAPPA_CIRCLE * g * a)


def torque_slider(t, ite):
    """Lan & Lee Example I, M(t) [N m]; `ite(c, a, b)` is `a if c else b`
    (Python's or Exudyn's symbolic IfThenElse, evaluated in C++)."""
    return ite(t < 0.5, 0.02 * t, ite(t < 0.7, 0.01 + 0 * t,
                                      ite(t < 1.2, 0.01 - 0.02 * (t - 0.7), 0 * t)))


def torque_fourbar(t, ite):
    """Lan & Lee Example II, M(t) [N m]; `ite` as in `torque_slider`."""
    return ite(t < 0.2, 500.0 * t, ite(t < 0.4, 100.0 + 0 * t,
                                       ite(t < 0.6, 100.0 - 500.0 * (t - 0.4), 0 * t)))


def torque_load(exu, mbs, node, torque):
    """The input torque on `node`'s rotation coordinate, as a symbolic load
    user function (no Python call in the solve); returns the handle to keep."""
    from exudyn.itemInterface import MarkerNodeCoordinate, LoadCoordinate
    from exudyn.utilities import CreateSymbolicUserFunction

    def uf(mbs, t, load):
        return torque(t, exu.symbolic.IfThenElse)

    m_rot = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=2))
    load = mbs.AddLoad(LoadCoordinate(markerNumber=m_rot, loadUserFunction=uf))
    sym = CreateSymbolicUserFunction(mbs, uf, "loadUserFunction", load)
    mbs.SetLoadParameter(load, "loadUserFunction", sym)
    return sym


CASES = {
    "slider": dict(
        file="slider_crank.mech", duration=2.0, t_err=2.0, cols=["crank.angle", "slider.x"],
        extra=["mid.deflection"],
        cmech_dt=["20ms,5", "10ms,5", "5ms,5", "5ms", "2.5ms,5", "2.5ms", "1.25ms,5", "1.25ms",
                  "0.625ms"],
        exudyn=[(10e-3, 2, 8), (5e-3, 2, 8), (5e-3, 4, 16), (2.5e-3, 4, 16), (2.5e-3, 4, 32),
                (1.25e-3, 4, 32), (1.25e-3, 4, 64)],
        exudyn_check=(0.3125e-3, 4, 64), ref_dt="0.3125ms",
        edits=[(r"extensible(\s*)= off", r"extensible\1= on"),
               (r"rotary_inertia(\s*)= off", r"rotary_inertia\1= on")]),
    "fourbar": dict(
        file="four_bar.mech", duration=1.5, t_err=0.9, cols=["crank.angle", "mid.deflection"],
        extra=[],
        cmech_dt=["10ms,10", "5ms,10", "5ms", "2.5ms", "1.25ms", "0.625ms"],
        exudyn=[(5e-3, 8, 0), (5e-3, 16, 0), (2.5e-3, 16, 0), (2.5e-3, 32, 0), (1.25e-3, 32, 0),
                (1.25e-3, 64, 0), (0.625e-3, 64, 0), (0.625e-3, 128, 0)],
        exudyn_check=(0.15625e-3, 128, 0), ref_dt="0.15625ms",
        edits=[(r"extensible = off; rotary_inertia = off",
                "extensible = on; rotary_inertia = on")]),
}
# Exudyn's Newton: modified, relative tolerance 1e-6 (not its default 1e-8: the module doc)
NEWTON = dict(modified=True, rtol=1e-6)
REF_ARGS = ["--nodes", "80", "--scheme", "energy-momentum", "--shapes-every", "100000"]


def variant(case, cache):
    """The cmech file with the flexible links extensible and with rotary
    inertia (Exudyn's beam), written to the cache; its path."""
    c = CASES[case]
    with open(os.path.join(pe.ROOT, "mechanisms", c["file"])) as f:
        text = f.read()
    for pat, rep in c["edits"]:
        text, n = re.subn(pat, rep, text)
        assert n > 0, f"edit {pat!r} matched nothing in {c['file']}"
    path = os.path.join(cache, c["file"].replace(".mech", "_exudyn.mech"))
    with open(path, "w") as f:
        f.write(text)
    return path


def read_cols(path, cols):
    import csv
    with open(path) as f:
        r = csv.reader(f)
        head = next(r)
        ks = [head.index(c) for c in cols]
        ts, ys = [], [[] for _ in cols]
        for row in r:
            ts.append(float(row[0]))
            for j, k in enumerate(ks):
                ys[j].append(float(row[k]))
    return ts, dict(zip(cols, ys))


def rel_errors(ref, ts, ys, cols, t_max):
    """{col: max_t |y - ref| / max_t |ref|} over t <= t_max."""
    rt, ry = ref
    out = {}
    for c in cols:
        peak = max(abs(v) for t, v in zip(rt, ry[c]) if t <= t_max + 1e-12)
        err = max(abs(y - pe.interp(rt, ry[c], t)) for t, y in zip(ts, ys[c])
                  if t <= t_max + 1e-12)
        out[c] = err / peak
    return out


def exudyn_slider(dt, t_end, n_crank, n_conrod, scheme):
    """Exudyn's slider-crank: ((wall, CPU) of the solve [s], t, {col: series},
    Newton iterations)."""
    import exudyn as exu
    from exudyn.itemInterface import (
        NodeRigidBody2D, NodePointGround, ObjectBeamGeometricallyExact2D, MarkerNodeCoordinate,
        MarkerNodePosition, ObjectConnectorCoordinate, ObjectJointRevolute2D, SensorNode)

    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    d, nu, rho = 10e-3, 0.3, 2770.0

    def beam(x0, length, n, e):
        nodes = [mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[x0 + length * k / n, 0, 0]))
                 for k in range(n + 1)]
        for k in range(n):
            mbs.AddObject(ObjectBeamGeometricallyExact2D(
                nodeNumbers=[nodes[k], nodes[k + 1]], length=length / n,
                **beam_props(e, nu, rho, d)))
        return nodes

    crank = beam(0.0, 0.152, n_crank, 1e9)
    conrod = beam(0.152, 0.304, n_conrod, 50e6)
    ground = mbs.AddNode(NodePointGround())

    def fix(node, coord):
        mg = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground, coordinate=coord))
        mn = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=coord))
        mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[mg, mn]))

    fix(crank[0], 0)  # O: revolute to ground
    fix(crank[0], 1)
    fix(conrod[-1], 1)  # S: slider along x at y = 0
    mbs.AddObject(ObjectJointRevolute2D(markerNumbers=[
        mbs.AddMarker(MarkerNodePosition(nodeNumber=crank[-1])),
        mbs.AddMarker(MarkerNodePosition(nodeNumber=conrod[0]))]))  # C
    keep = torque_load(exu, mbs, crank[0], torque_slider)  # noqa: F841 (held for the solve)
    sens = {k: mbs.AddSensor(SensorNode(nodeNumber=n, storeInternal=True, outputVariableType=v))
            for k, n, v in [("rot", crank[0], exu.OutputVariableType.Coordinates),
                            ("a", conrod[0], exu.OutputVariableType.Position),
                            ("b", conrod[-1], exu.OutputVariableType.Position),
                            ("c", conrod[n_conrod // 2], exu.OutputVariableType.Position)]}
    assert n_conrod % 2 == 0
    wall, its, data = solve(exu, mbs, sens, dt, t_end, scheme)
    ts = [r[0] for r in data["rot"]]
    cols = {"crank.angle": [r[3] for r in data["rot"]],
            "slider.x": [r[1] for r in data["b"]],
            "mid.deflection": mid_deflection(data)}
    return wall, ts, cols, its


def exudyn_fourbar(dt, t_end, n_coupler, scheme):
    """Exudyn's four-bar: ((wall, CPU) of the solve [s], t, {col: series},
    Newton iterations)."""
    import exudyn as exu
    from exudyn.itemInterface import (
        NodeRigidBody2D, ObjectGround, ObjectRigidBody2D, ObjectBeamGeometricallyExact2D,
        MarkerNodePosition, MarkerBodyPosition, ObjectJointRevolute2D, SensorNode)

    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    d, nu, rho = 40e-3, 0.3, 7847.0
    a, i = circle(d)
    o, b, p, q = (0.0, 0.0), (0.5, 0.0), (0.75, math.sqrt(1.0 - 0.25**2)), (1.0, 0.0)

    def rigid(s, e):
        length = math.hypot(e[0] - s[0], e[1] - s[1])
        phi = math.atan2(e[1] - s[1], e[0] - s[0])
        m = rho * a * length
        node = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[
            0.5 * (s[0] + e[0]), 0.5 * (s[1] + e[1]), phi]))
        body = mbs.AddObject(ObjectRigidBody2D(
            nodeNumber=node, mass=m, inertia=m * length**2 / 12.0 + rho * i * length))
        return node, body, length

    crank_node, crank, lc = rigid(o, b)
    rocker_node, rocker, lr = rigid(p, q)
    coupler = [mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[
        b[0] + (p[0] - b[0]) * k / n_coupler, b[1] + (p[1] - b[1]) * k / n_coupler, 0]))
        for k in range(n_coupler + 1)]
    for k in range(n_coupler):
        mbs.AddObject(ObjectBeamGeometricallyExact2D(
            nodeNumbers=[coupler[k], coupler[k + 1]], length=1.0 / n_coupler,
            **beam_props(2.1e8, nu, rho, d)))
    ground = mbs.AddObject(ObjectGround())

    def pin(m1, m2):
        mbs.AddObject(ObjectJointRevolute2D(markerNumbers=[mbs.AddMarker(m1), mbs.AddMarker(m2)]))

    pin(MarkerBodyPosition(bodyNumber=ground, localPosition=[o[0], o[1], 0]),
        MarkerBodyPosition(bodyNumber=crank, localPosition=[-lc / 2, 0, 0]))  # O
    pin(MarkerBodyPosition(bodyNumber=crank, localPosition=[lc / 2, 0, 0]),
        MarkerNodePosition(nodeNumber=coupler[0]))  # B
    pin(MarkerNodePosition(nodeNumber=coupler[-1]),
        MarkerBodyPosition(bodyNumber=rocker, localPosition=[-lr / 2, 0, 0]))  # P
    pin(MarkerBodyPosition(bodyNumber=rocker, localPosition=[lr / 2, 0, 0]),
        MarkerBodyPosition(bodyNumber=ground, localPosition=[q[0], q[1], 0]))  # Q
    keep = torque_load(exu, mbs, crank_node, torque_fourbar)  # noqa: F841
    assert n_coupler % 2 == 0
    sens = {k: mbs.AddSensor(SensorNode(nodeNumber=n, storeInternal=True, outputVariableType=v))
            for k, n, v in [("rot", crank_node, exu.OutputVariableType.Coordinates),
                            ("a", coupler[0], exu.OutputVariableType.Position),
                            ("b", coupler[-1], exu.OutputVariableType.Position),
                            ("c", coupler[n_coupler // 2], exu.OutputVariableType.Position)]}
    wall, its, data = solve(exu, mbs, sens, dt, t_end, scheme)
    ts = [r[0] for r in data["rot"]]
    cols = {"crank.angle": [r[3] for r in data["rot"]], "mid.deflection": mid_deflection(data)}
    return wall, ts, cols, its


def mid_deflection(data):
    """cmech's `deflection(link)`: signed distance of the mid-span point from
    the chord, cross(b - a, c - a) / |b - a| [m]."""
    out = []
    for ra, rb, rc in zip(data["a"], data["b"], data["c"]):
        dx, dy = rb[1] - ra[1], rb[2] - ra[2]
        out.append((dx * (rc[2] - ra[2]) - dy * (rc[1] - ra[1])) / math.hypot(dx, dy))
    return out


def solve(exu, mbs, sens, dt, t_end, scheme):
    """Assemble and run SolveDynamic (timed alone): (wall, CPU), Newton
    iterations, {sensor: stored rows}."""
    mbs.Assemble()
    st = exu.SimulationSettings()
    st.solution.file.write = False
    st.solution.sensors.writePeriod = dt
    st.show.statistics = False
    st.show.computationTime = False
    ti = st.timeIntegration
    ti.numberOfSteps = int(round(t_end / dt))
    ti.endTime = t_end
    ti.verboseMode = 0
    ti.newton.useModifiedNewton = NEWTON["modified"]
    ti.newton.relativeTolerance = NEWTON["rtol"]
    if scheme == "trap":
        solver = exu.DynamicSolverType.TrapezoidalIndex2
    else:
        solver = exu.DynamicSolverType.GeneralizedAlpha
        ti.generalizedAlpha.spectralRadius = scheme
        ti.generalizedAlpha.computeInitialAccelerations = True
    c0, t0 = time.process_time(), time.perf_counter()
    ok = mbs.SolveDynamic(st, solverType=solver)
    wall = (time.perf_counter() - t0, time.process_time() - c0)
    if not ok:
        raise RuntimeError("Exudyn's SolveDynamic failed")
    its = mbs.sys["dynamicSolver"].it.newtonStepsCount
    return wall, its, {k: mbs.GetSensorStoredData(s) for k, s in sens.items()}


def exudyn_case(case, dt, n1, n2, scheme):
    c = CASES[case]
    if case == "slider":
        return exudyn_slider(dt, c["duration"], n1, n2, scheme)
    return exudyn_fourbar(dt, c["duration"], n1, scheme)


def fastest(a, b):
    """Elementwise minimum of two (wall, CPU) pairs."""
    return (min(a[0], b[0]), min(a[1], b[1]))


def cost_at(front, err):
    """Exudyn's CPU time [s] at error `err` on its error-vs-CPU Pareto front
    `front` ((error, CPU) sorted by error), log-log linear between the two
    runs that bracket `err`; None outside the front."""
    for (e1, c1), (e2, c2) in zip(front, front[1:]):
        if e1 <= err <= e2:
            w = math.log(err / e1) / math.log(e2 / e1) if e2 > e1 else 0.0
            return math.exp((1 - w) * math.log(c1) + w * math.log(c2))
    return front[0][1] if front and err == front[0][0] else None


def pareto(points):
    """The non-dominated (error, CPU) points, sorted by error."""
    out = []
    for e, c in sorted(points):
        if not out or c < out[-1][1]:
            out.append((e, c))
    return out


def ratios(rows, key):
    """For every cmech row: Exudyn's cheapest run at equal or better error
    (CPU ratio, that run) and the interpolated CPU ratio on Exudyn's front."""
    ex = [(key(r[1]), r[2][1], r[0]) for r in rows if r[0].startswith("Exudyn")]
    front = pareto([(e, c) for e, c, _ in ex])
    out = []
    for name, e, (_, cpu), _, _ in rows:
        if not name.startswith("cmech"):
            continue
        err = key(e)
        better = [(c, n) for ee, c, n in ex if ee <= err]
        cheapest = min(better) if better else None
        interp = cost_at(front, err)
        out.append((name, err, cpu, cheapest, interp))
    return out


def main(args):
    case = args.case
    c = CASES[case]
    cache = os.path.join(pe.ROOT, "target", "peer")
    os.makedirs(cache, exist_ok=True)
    mech = variant(case, cache)
    cols = c["cols"] + c["extra"]
    scheme_ex = "trap" if case == "slider" else 0.8
    scheme_name = "trapezoidal" if case == "slider" else "generalized-alpha 0.8"

    ref_args = ["--dt", c["ref_dt"]] + REF_ARGS
    ref_out = os.path.join(cache, f"{case}_reference_{c['ref_dt']}")
    if not os.path.exists(os.path.join(ref_out, "timeseries.csv")):
        print(f"computing the {case} reference (cmech {' '.join(ref_args)}) ...", file=sys.stderr)
        pe.run_cmech(ref_out, ref_args, mech)
    ref = read_cols(os.path.join(ref_out, "timeseries.csv"), cols)

    if args.check:
        dt, n1, n2 = c["exudyn_check"]
        wall, ts, ys, its = exudyn_case(case, dt, n1, n2, scheme_ex)
        e = rel_errors(ref, ts, ys, cols, c["t_err"])
        els = f"{n1}+{n2}" if n2 else f"{n1}"
        print(f"converged Exudyn (dt = {dt * 1e3:g} ms, {els} elements, {wall[0]:.1f} s) "
              "against the cmech reference: "
              + ", ".join(f"{k} {v:.2e}" for k, v in e.items()))

    rows = []
    for spec in args.cmech_dt or c["cmech_dt"]:
        dt, _, nodes = spec.partition(",")
        out = os.path.join(cache, f"{case}_cmech_{dt}_{nodes}")
        run = ["--dt", dt] + (["--scheme", args.cmech_scheme] if args.cmech_scheme else [])
        run += ["--nodes", nodes] if nodes else []
        wall, summary = pe.run_cmech(out, run, mech)
        for _ in range(args.repeat - 1):
            wall = fastest(wall, pe.run_cmech(out, run, mech)[0])
        ts, ys = read_cols(os.path.join(out, "timeseries.csv"), cols)
        grid = "+".join(str(g["intervals"]) for g in summary["settings"]["grid"])
        rows.append((f"cmech {args.cmech_scheme or 'file'} dt = {dt} ({grid} int.)",
                     rel_errors(ref, ts, ys, cols, c["t_err"]), wall, "whole process",
                     summary["newton_iterations"]["total"] / summary["steps"]))
    runs = c["exudyn"]
    if args.exudyn:
        runs = [tuple(float(v) if k == 0 else int(v) for k, v in enumerate(r.split(",")))
                for r in args.exudyn]
        runs = [r if len(r) == 3 else r + (0,) for r in runs]
    for dt, n1, n2 in runs:
        wall, ts, ys, its = exudyn_case(case, dt, n1, n2, scheme_ex)
        for _ in range(args.repeat - 1):
            wall = fastest(wall, exudyn_case(case, dt, n1, n2, scheme_ex)[0])
        els = f"{n1}+{n2}" if n2 else f"{n1}"
        rows.append((f"Exudyn {'trap' if scheme_ex == 'trap' else 'ga(0.8)'} dt = {dt * 1e3:g} ms "
                     f"({els} el.)", rel_errors(ref, ts, ys, cols, c["t_err"]), wall,
                     "solve only", its / (c["duration"] / dt)))

    print(f"{c['file']} with extensible, rotary-inertia flexible links, {c['duration']:g} s, "
          f"cmech's file scheme / Exudyn {scheme_name}; error = max |probe - ref| / max |ref| "
          f"for t <= {c['t_err']:g} s; worst of {', '.join(c['cols'])}")
    head = "".join(f" {k:>15}" for k in cols)
    print(f"{'run':<40}{head} {'worst':>9} {'wall [s]':>9} {'CPU [s]':>8}  {'timed':<14} "
          f"{'its/step':>8}")
    for name, e, (wall, cpu), what, its in rows:
        worst = max(e[k] for k in c["cols"])
        vals = "".join(f" {e[k]:>15.2e}" for k in cols)
        print(f"{name:<40}{vals} {worst:>9.2e} {wall:>9.3f} {cpu:>8.3f}  {what:<14} {its:>8.2f}")
    keys = [("worst", lambda e: max(e[k] for k in c["cols"]))]
    keys += [(k, lambda e, k=k: e[k]) for k in c["extra"]]
    for label, key in keys:
        print(f"CPU ratio Exudyn / cmech at equal or better accuracy ({label}): the cheapest "
              "Exudyn run at <= cmech's error; interpolated log-log on Exudyn's error-CPU front")
        for name, err, cpu, cheapest, interp in ratios(rows, key):
            a = f"{cheapest[0] / cpu:6.2f}x ({cheapest[1]})" if cheapest else "  none"
            b = f"{interp / cpu:6.2f}x" if interp else "outside the front"
            print(f"  {name:<38} error {err:.2e}: {a}; interpolated {b}")

#!/usr/bin/env python3
"""Peer comparison on the paper's steel rod (issue 12): Exudyn against cmech.

Builds `mechanisms/steel_rod.mech` in Exudyn (`pip install exudyn`): 32
`ObjectBeamGeometricallyExact2D` elements (2-node, NodeRigidBody2D), the same
material and section (E = 200 GPa, G = 80 GPa, rho = 7850 kg/m^3, 12.7 x 3.2 mm,
kappa = 5/6, rotary inertia rho*I), clamped at the origin along x, bent by the
vertical tip force P that cmech's `initial static` finds (read from its
summary.json) and released from rest at t = 0. Exudyn: static solve under P,
then trapezoidal (TrapezoidalIndex2, Newmark 1/4, 1/2) with modified Newton at
relative tolerance 1e-6 (`--exudyn-rtol`; Exudyn's default 1e-8 gives the same
error about 15 % slower), dt = 0.625 ms, 2 s. cmech cannot be made extensible-free in Exudyn's element:
EA = E*A (inextensibility in cmech; the axial strain is ~1e-6).

Times Exudyn's SolveDynamic alone and cmech's whole process (`cmech run`,
parse + static solve + 2 s + writing every output), in one run on one
machine, and gives each run's max |tip.y error| for t <= 1 s against a
converged cmech reference (energy-momentum, dt = 0.125 ms, 64 intervals;
cached in target/peer/). Not part of `cargo test`.

    python3 tools/peer_exudyn.py                 # build release first: cargo build --release
    python3 tools/peer_exudyn.py --cmech-dt 1ms 2ms --exudyn-dt 0.625e-3 1.25e-3
    python3 tools/peer_exudyn.py --case slider [--check]   # tools/peer_exudyn_mechanisms.py
    python3 tools/peer_exudyn.py --case fourbar [--check]
"""

import argparse
import csv
import json
import resource
import math
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ROD = os.path.join(ROOT, "mechanisms", "steel_rod.mech")

# the rod of mechanisms/steel_rod.mech
L = 1.11
E, G, RHO = 200e9, 80e9, 7850.0
W, T = 12.7e-3, 3.2e-3
A = W * T
I = W * T**3 / 12.0
KAPPA = 5.0 / 6.0
TIP_Y = 0.4061


def cmech_bin():
    return os.environ.get("CMECH_BIN", os.path.join(ROOT, "target", "release", "cmech"))


def read_series(path, col):
    """(t, column) lists of a cmech timeseries.csv."""
    with open(path) as f:
        r = csv.reader(f)
        head = next(r)
        k = head.index(col)
        ts, ys = [], []
        for row in r:
            ts.append(float(row[0]))
            ys.append(float(row[k]))
    return ts, ys


def run_cmech(out, args, mech=ROD):
    """Run cmech on `mech`: (wall, CPU) time of the whole process [s] and its summary."""
    cmd = [cmech_bin(), "run", mech, "-o", out] + args
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
    with open(os.path.join(out, "summary.json")) as f:
        return (wall, cpu), json.load(f)


def reference(cache):
    out = os.path.join(cache, "reference")
    if not os.path.exists(os.path.join(out, "timeseries.csv")):
        print("computing the reference (energy-momentum, dt = 0.125 ms, 64 intervals, 1 s) ...",
              file=sys.stderr)
        run_cmech(out, ["--dt", "0.125ms", "--nodes", "64", "--duration", "1",
                        "--scheme", "energy-momentum", "--shapes-every", "100000"])
    return read_series(os.path.join(out, "timeseries.csv"), "tip.y")


def interp(ts, ys, t):
    """Linear interpolation on a uniform grid (the reference's 0.125 ms grid
    contains every compared time, so this is a lookup up to roundoff)."""
    dt = ts[1] - ts[0]
    i = min(max(int((t - ts[0]) / dt), 0), len(ts) - 2)
    w = (t - ts[i]) / (ts[i + 1] - ts[i])
    return (1 - w) * ys[i] + w * ys[i + 1]


def max_error(ref, ts, ys, t_max=1.0):
    rt, ry = ref
    return max(abs(y - interp(rt, ry, t)) for t, y in zip(ts, ys) if t <= t_max + 1e-12)


def exudyn_rod(p, dt, t_end, elements=32, rtol=1e-6):
    """Exudyn's solve of the released rod: ((wall, CPU) of the solve [s], t,
    tip.y, Newton iterations, the static tip position)."""
    import exudyn as exu
    from exudyn.itemInterface import (
        NodeRigidBody2D, NodePointGround, ObjectGround, ObjectBeamGeometricallyExact2D,
        MarkerNodeCoordinate, MarkerNodePosition, ObjectConnectorCoordinate,
        LoadForceVector, SensorNode)

    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    nodes = [mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[L * i / elements, 0, 0]))
             for i in range(elements + 1)]
    for i in range(elements):
        mbs.AddObject(ObjectBeamGeometricallyExact2D(
            nodeNumbers=[nodes[i], nodes[i + 1]],
            length=L / elements,
            massPerLength=RHO * A,
            crossSectionInertia=RHO * I,
            bendingStiffness=E * I,
            axialStiffness=E * A,
            shearStiffness=KAPPA * G * A))
    ground = mbs.AddNode(NodePointGround())
    mbs.AddObject(ObjectGround())
    for c in range(3):
        mg = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground, coordinate=min(c, 1)))
        mn = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nodes[0], coordinate=c))
        mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[mg, mn]))
    tip = mbs.AddMarker(MarkerNodePosition(nodeNumber=nodes[-1]))
    load = mbs.AddLoad(LoadForceVector(markerNumber=tip, loadVector=[0, p, 0]))
    sensor = mbs.AddSensor(SensorNode(nodeNumber=nodes[-1], storeInternal=True,
                                      outputVariableType=exu.OutputVariableType.Position))
    mbs.Assemble()

    st = exu.SimulationSettings()
    st.staticSolver.numberOfLoadSteps = 20
    st.staticSolver.verboseMode = 0
    st.solution.file.write = False
    st.solution.sensors.writePeriod = dt
    st.show.statistics = False
    st.show.computationTime = False
    mbs.SolveStatic(st, updateInitialValues=True)
    static_tip = mbs.GetNodeOutput(nodes[-1], exu.OutputVariableType.Position)

    mbs.SetLoadParameter(load, "loadVector", [0, 0, 0])  # released from rest
    ti = st.timeIntegration
    ti.numberOfSteps = int(round(t_end / dt))
    ti.endTime = t_end
    ti.verboseMode = 0
    ti.newton.useModifiedNewton = True
    ti.newton.relativeTolerance = rtol
    ti.generalizedAlpha.computeInitialAccelerations = True
    c0, t0 = time.process_time(), time.perf_counter()
    mbs.SolveDynamic(st, solverType=exu.DynamicSolverType.TrapezoidalIndex2)
    wall = (time.perf_counter() - t0, time.process_time() - c0)
    its = mbs.sys["dynamicSolver"].it.newtonStepsCount
    data = mbs.GetSensorStoredData(sensor)
    return wall, [r[0] for r in data], [r[2] for r in data], its, static_tip


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", choices=["rod", "slider", "fourbar"], default="rod",
                    help="slider, fourbar: tools/peer_exudyn_mechanisms.py")
    ap.add_argument("--cmech-dt", nargs="+", default=None, metavar="DT[,NODES]",
                    help="rod: 1ms 2ms; slider, fourbar: also the intervals (`--nodes`)")
    ap.add_argument("--exudyn-dt", nargs="+", type=float, default=[0.625e-3], help="rod only")
    ap.add_argument("--duration", type=float, default=2.0, help="rod only")
    ap.add_argument("--exudyn-rtol", type=float, default=1e-6,
                    help="rod only: Exudyn's Newton relative tolerance (its default is 1e-8; "
                         "1e-6 gives the same error faster, as on the slider-crank and four-bar)")
    ap.add_argument("--exudyn", nargs="+", default=None, metavar="DT,N[,N]",
                    help="slider, fourbar: Exudyn runs, step [s] and elements per flexible link")
    ap.add_argument("--cmech-scheme", default=None,
                    help="slider, fourbar: cmech's --scheme (default: the file's)")
    ap.add_argument("--repeat", type=int, default=3,
                    help="slider, fourbar: the fastest of N runs (wall and CPU each)")
    ap.add_argument("--check", action="store_true",
                    help="slider, fourbar: also a converged Exudyn run against the reference")
    args = ap.parse_args()
    if args.case != "rod":
        sys.dont_write_bytecode = True  # no tools/__pycache__
        import peer_exudyn_mechanisms
        peer_exudyn_mechanisms.main(args)
        return
    args.cmech_dt = args.cmech_dt or ["1ms", "2ms"]
    cache = os.path.join(ROOT, "target", "peer")
    os.makedirs(cache, exist_ok=True)
    ref = reference(cache)

    rows = []
    p = None
    for dt in args.cmech_dt:
        out = os.path.join(cache, "cmech_" + dt)
        wall, summary = run_cmech(out, ["--dt", dt, "--duration", str(args.duration)])
        p = summary["found_load"]
        ts, ys = read_series(os.path.join(out, "timeseries.csv"), "tip.y")
        grid = summary["settings"]["grid"][0]
        rows.append((f"cmech ga(0.8) dt = {dt} ({grid['intervals']} intervals)",
                     max_error(ref, ts, ys), wall, "whole process",
                     summary["newton_iterations"]["total"] / summary["steps"]))
    for dt in args.exudyn_dt:
        wall, ts, ys, its, tip0 = exudyn_rod(p, dt, args.duration, rtol=args.exudyn_rtol)
        print(f"Exudyn static tip ({tip0[0]:.5f}, {tip0[1]:.5f}) m under P = {p:.4f} N "
              f"(cmech: y = {TIP_Y})", file=sys.stderr)
        rows.append((f"Exudyn trapezoidal dt = {dt * 1e3:g} ms (32 el., rtol {args.exudyn_rtol:g})",
                     max_error(ref, ts, ys), wall, "solve only", its / (args.duration / dt)))

    print(f"steel rod released from P = {p:.4f} N, {args.duration:g} s; "
          "error = max |tip.y - ref| for t <= 1 s")
    print(f"{'run':<48} {'error [m]':>10} {'wall [s]':>9} {'CPU [s]':>8}  {'timed':<14} "
          f"{'its/step':>8}")
    for name, err, (wall, cpu), what, its in rows:
        print(f"{name:<48} {err:>10.2e} {wall:>9.3f} {cpu:>8.3f}  {what:<14} {its:>8.2f}")
    ex = [r for r in rows if r[0].startswith("Exudyn")]
    if ex:
        (ew, ec) = ex[0][2]
        for name, err, (wall, cpu), _, _ in rows:
            if name.startswith("cmech"):
                print(f"{name}: {ew / wall:.2f}x (wall), {ec / cpu:.2f}x (CPU) faster than "
                      f"{ex[0][0]}, error ratio {err / ex[0][1]:.2f}")


if __name__ == "__main__":
    main()

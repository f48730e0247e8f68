#!/usr/bin/env python3
"""Wall and CPU time of `cmech advise` against one `cmech run` of the same
file, whole processes, taken in turn (advise, run, advise, run, ...) so that a
drift of the machine's speed hits both alike; the ratio is taken pair by pair.

    python3 tools/time_advise.py [FILE ...] [--rel 1e-2] [--jobs 2] [-n 15]
    CMECH_BIN=path/to/cmech python3 tools/time_advise.py mechanisms/four_bar.mech

Default FILE: mechanisms/four_bar.mech (issue 15's case); `--all` takes every
shipped file. Run it on an idle machine with at least `--jobs` cores: the
advice's variants run on `--jobs` threads, one run on one. One warm-up pair
is not counted. Output per file: the medians (and min, max) of wall and CPU
seconds of each command and of the pairwise ratios advise / run.

Not part of `cargo test` (a timing, not a test); the instruction counts that
do not depend on the machine's load are `tools/count_advise.sh`.
"""

import argparse
import glob
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time


def timed(cmd):
    """Wall and CPU (user + sys of the child) seconds of one run of `cmd`."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        sys.exit(f"{' '.join(cmd)} exited {done.returncode}:\n{done.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def spread(xs):
    return f"{statistics.median(xs):8.4f} ({min(xs):.4f} … {max(xs):.4f})"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="*")
    ap.add_argument("--all", action="store_true", help="every mechanisms/*.mech")
    ap.add_argument("--rel", default="1e-2")
    ap.add_argument("--jobs", default="2")
    ap.add_argument("-n", type=int, default=15, help="counted pairs per file")
    a = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    binary = os.environ.get("CMECH_BIN")
    if not binary:
        subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=root, check=True)
        binary = os.path.join(root, "target", "release", "cmech")
    files = a.files or ([] if a.all else [os.path.join(root, "mechanisms", "four_bar.mech")])
    if a.all:
        files += sorted(glob.glob(os.path.join(root, "mechanisms", "*.mech")))
    print(f"cores {os.cpu_count()}, load {os.getloadavg()[0]:.2f}, --accuracy {a.rel} --jobs {a.jobs}, "
          f"{a.n} pairs after one warm-up")
    print("file | advise wall s | run wall s | wall ratio | cpu ratio")
    with tempfile.TemporaryDirectory() as work:
        for f in files:
            adv = [binary, "advise", f, "--accuracy", a.rel, "--jobs", a.jobs, "-o", f"{work}/adv"]
            run = [binary, "run", f, "-o", f"{work}/run"]
            timed(adv)
            timed(run)
            aw, rw, wr, cr = [], [], [], []
            for _ in range(a.n):
                (w1, c1), (w2, c2) = timed(adv), timed(run)
                aw.append(w1)
                rw.append(w2)
                wr.append(w1 / w2)
                cr.append(c1 / c2 if c2 > 0 else float("nan"))
            name = os.path.basename(f)
            print(f"{name} | {spread(aw)} | {spread(rw)} | {spread(wr)} | {statistics.median(cr):.2f}")
    print(f"load after {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()

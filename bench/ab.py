#!/usr/bin/env python3
"""Alternating A/B timing of granavg builds on the bench snapshot, for changes too small for
compare.sh's best-of-few: many rounds, the builds taking turns, each run's wall time and
child CPU (user + system) reported as 10th percentile / 25th percentile / median, which a
noisy host moves less than a mean.

    bench/ab.py [--rounds N] [--gap S] [--threads T] NAME=BINARY [NAME=BINARY ...] [-- ARGS...]

ARGS (default: the bench work of compare.sh's avg section, every field in 10x10x10 cells
with slices weights) follow `average`; each build writes to its own folder under /tmp.
--gap S sleeps S seconds before every run: on this VM a run that starts seconds after the
previous one is slower (free memory handed back to the host; bench/performance-notes.md,
session 12), and that is how users run granavg.
"""
import argparse, os, statistics, sys, time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from measure import timed  # noqa: E402  (the one way the bench times a command)

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
data = os.environ.get("BENCH_DATA", os.path.join(root, "target", "bench-data"))
keywords = "pos,vel,id,force,force_normal,force_tangential,torque,history,contactArea,delta,contactPoint"

argv = sys.argv[1:]
extra = []
if "--" in argv:
    i = argv.index("--")
    argv, extra = argv[:i], argv[i + 1:]
ap = argparse.ArgumentParser()
ap.add_argument("--rounds", type=int, default=40)
ap.add_argument("--gap", type=float, default=0.0)
ap.add_argument("--threads", default="2")
ap.add_argument("builds", nargs="+", metavar="NAME=BINARY")
a = ap.parse_args(argv)
if not extra:
    extra = [os.path.join(data, "big.particles"), "--contacts", os.path.join(data, "big.contacts"),
             "--liggghts-keywords", keywords, "--bins", "10,10,10", "--weight", "slices"]
builds = [b.split("=", 1) for b in a.builds]
if any(len(b) != 2 for b in builds):
    sys.exit("ab.py: give each build as NAME=BINARY")
wall = {n: [] for n, _ in builds}
cpu = {n: [] for n, _ in builds}
for _ in range(a.rounds):
    for name, binary in builds:
        if a.gap:
            time.sleep(a.gap)
        cmd = [binary, "average"] + extra + ["--threads", a.threads, "--quiet", "--out", f"/tmp/ab-{name}"]
        w, ru, rc, _, err = timed(cmd)
        if rc != 0:
            sys.exit(f"ab.py: {name} failed: {err.strip()}")
        wall[name].append(w * 1e3)
        cpu[name].append((ru.ru_utime + ru.ru_stime) * 1e3)


def q(x, f):
    x = sorted(x)
    return x[int(f * (len(x) - 1))]


print(f"{a.rounds} rounds, gap {a.gap} s, {a.threads} threads; ms as p10 / p25 / median")
for name, _ in builds:
    w, c = wall[name], cpu[name]
    print(f"{name:12s} wall {q(w, .1):.1f} / {q(w, .25):.1f} / {statistics.median(w):.1f}"
          f"   cpu {q(c, .1):.1f} / {q(c, .25):.1f} / {statistics.median(c):.1f}")

#!/usr/bin/env python3
"""Alternating A/B timing of granavg builds on the bench snapshot, for changes too small for
compare.sh's best-of-few: many rounds, the builds taking turns, each run's wall time and
child CPU (user + system) reported as 10th percentile / 25th percentile / median, which a
noisy host moves less than a mean.

    bench/ab.py [--rounds N] [--gap S] [--threads T] [--phases] NAME=BINARY [NAME=BINARY ...] [-- ARGS...]

ARGS (default: the bench work of compare.sh's avg section, every field in 10x10x10 cells
with slices weights) follow `average`; each build writes to its own folder under /tmp.
--gap S sleeps S seconds before every run: on this VM a run that starts seconds after the
previous one is slower (free memory handed back to the host; bench/performance-notes.md,
session 12), and that is how users run granavg.
--phases also reports the phases `average` prints under GRANAVG_PROFILE=1 (first read,
add_snapshot, finish, outputs, total: its own clock, without process start and exit).
"""
import argparse, os, re, statistics, sys, time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from measure import timed  # noqa: E402  (the one way the bench times a command)

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
data = os.environ.get("BENCH_DATA", os.path.join(root, "target", "bench-data"))
with open(os.path.join(root, "bench", "keywords")) as f:
    keywords = f.read().strip()  # the bench snapshot's pair/gran/local keywords, as compare.sh

argv = sys.argv[1:]
extra = []
if "--" in argv:
    i = argv.index("--")
    argv, extra = argv[:i], argv[i + 1:]
ap = argparse.ArgumentParser()
ap.add_argument("--rounds", type=int, default=40)
ap.add_argument("--gap", type=float, default=0.0)
ap.add_argument("--threads", default="2")
ap.add_argument("--phases", action="store_true")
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
PHASES = [("read", r"first read ([0-9.]+) s"), ("add", r"add_snapshot ([0-9.]+) s"),
          ("finish", r"finish ([0-9.]+) s"), ("out", r"outputs ([0-9.]+) s"),
          ("total", r"total ([0-9.]+) s")]
phases = {n: {k: [] for k, _ in PHASES} for n, _ in builds}
if a.phases:
    os.environ["GRANAVG_PROFILE"] = "1"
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
        if a.phases:
            line = next((l for l in err.splitlines() if l.startswith("phases")), None)
            if line is None:
                sys.exit(f"ab.py: {name} printed no phases (a build without GRANAVG_PROFILE?)")
            for k, pat in PHASES:
                m = re.search(pat, line)
                if m:
                    phases[name][k].append(float(m.group(1)) * 1e3)


def q(x, f):
    x = sorted(x)
    return x[int(f * (len(x) - 1))]


print(f"{a.rounds} rounds, gap {a.gap} s, {a.threads} threads; ms as p10 / p25 / median")
for name, _ in builds:
    w, c = wall[name], cpu[name]
    print(f"{name:12s} wall {q(w, .1):.1f} / {q(w, .25):.1f} / {statistics.median(w):.1f}"
          f"   cpu {q(c, .1):.1f} / {q(c, .25):.1f} / {statistics.median(c):.1f}")
    if a.phases:
        print(f"{'':12s} " + "  ".join(f"{k} {statistics.median(v):.1f}/{min(v):.1f}"
                                          for k, v in phases[name].items() if v) + "  (median/min)")

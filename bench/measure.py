#!/usr/bin/env python3
"""Runs one command and appends one JSON line to a results file.

Usage: measure.py RESULTS SECTION TOOL BYTES -- COMMAND...
The line holds the wall-clock seconds (perf_counter from the spawn to the reaping of the
process), user and system CPU seconds and the peak RSS (the child's own rusage, from wait4),
the exit status, the last line of stderr, and whatever the command printed as its last JSON
line on stdout ("report") or as "particle-steps/s: X" ("particle_steps_per_s").

Until session 8 the command ran under `/usr/bin/time -v`, which reports the same rusage
fields but whose own fork and exec added about 1.3 ms to every wall time (2 % of a
one-snapshot granavg run); wait4 gives them without a second process. One thing the wrapper
did better: the kernel starts a new process's peak RSS at that of the process it was forked
from, here this script (about 14 MB) rather than the small `time`. A peak at or below this
script's own is therefore unknown and written as null (`cat`, `sh`); every granavg, pandas
and OVITO run is far above it.
"""
import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import time


def timed(cmd):
    """Runs `cmd`; returns its wall seconds, its rusage (from wait4), its exit code, its
    stdout and its stderr."""
    # The outputs go to files, not pipes: the process is reaped with wait4, for its rusage,
    # rather than by communicate().
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=out, stderr=err)
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
        out.seek(0)
        err.seek(0)
        return wall, ru, os.waitstatus_to_exitcode(status), out.read(), err.read()


def main():
    results, section, tool, nbytes = sys.argv[1:5]
    if sys.argv[5] != "--":
        sys.exit("usage: measure.py RESULTS SECTION TOOL BYTES -- COMMAND...")
    cmd = sys.argv[6:]
    floor_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    wall, ru, rc, stdout, stderr = timed(cmd)

    line = {
        "section": section,
        "tool": tool,
        "bytes": int(nbytes),
        "wall": wall,
        "user": ru.ru_utime,
        "sys": ru.ru_stime,
        # Linux gives ru_maxrss in KiB, as /usr/bin/time -v printed it.
        "rss_kb": float(ru.ru_maxrss) if ru.ru_maxrss > floor_kb else None,
        "rss_floor_kb": floor_kb,
        "rc": rc,
        "command": cmd,
        "stderr_tail": (stderr.strip().splitlines() or [""])[-1][:300],
        "loadavg": os.getloadavg()[0],
    }
    for out in reversed(stdout.strip().splitlines()):
        if out.startswith("{"):
            try:
                line["report"] = json.loads(out)
                break
            except ValueError:
                pass
    m = re.search(r"particle-steps/s:\s*([0-9.eE+-]+)", stdout + stderr)
    if m:
        line["particle_steps_per_s"] = float(m.group(1))
    with open(results, "a") as f:
        f.write(json.dumps(line) + "\n")
    status = "ok" if rc == 0 else f"exit {rc}: {line['stderr_tail']}"
    print(f"  {tool:28s} {wall:8.3f} s wall  {line['rss_kb'] or 0:9.0f} KB  {status}")


if __name__ == "__main__":
    main()

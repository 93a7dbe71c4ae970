#!/usr/bin/env python3
"""Runs one command under /usr/bin/time -v and appends one JSON line to a results file.

Usage: measure.py RESULTS SECTION TOOL BYTES -- COMMAND...
The line holds the wall-clock seconds (perf_counter around the whole process), user and system
CPU seconds and the peak RSS (from /usr/bin/time -v), the exit status, the last line of stderr,
and whatever the command printed as its last JSON line on stdout ("report") or as
"particle-steps/s: X" ("particle_steps_per_s").
"""
import json
import os
import re
import subprocess
import sys
import tempfile
import time


def main():
    results, section, tool, nbytes = sys.argv[1:5]
    if sys.argv[5] != "--":
        sys.exit("usage: measure.py RESULTS SECTION TOOL BYTES -- COMMAND...")
    cmd = sys.argv[6:]
    with tempfile.NamedTemporaryFile("r", suffix=".time") as tf:
        t0 = time.perf_counter()
        p = subprocess.run(["/usr/bin/time", "-v", "-o", tf.name] + cmd,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        wall = time.perf_counter() - t0
        tv = tf.read()

    def field(label):
        m = re.search(re.escape(label) + r":\s*([0-9.]+)", tv)
        return float(m.group(1)) if m else None

    line = {
        "section": section,
        "tool": tool,
        "bytes": int(nbytes),
        "wall": wall,
        "user": field("User time (seconds)"),
        "sys": field("System time (seconds)"),
        "rss_kb": field("Maximum resident set size (kbytes)"),
        "rc": p.returncode,
        "command": cmd,
        "stderr_tail": (p.stderr.strip().splitlines() or [""])[-1][:300],
        "loadavg": os.getloadavg()[0],
    }
    for out in reversed(p.stdout.strip().splitlines()):
        if out.startswith("{"):
            try:
                line["report"] = json.loads(out)
                break
            except ValueError:
                pass
    m = re.search(r"particle-steps/s:\s*([0-9.eE+-]+)", p.stdout + p.stderr)
    if m:
        line["particle_steps_per_s"] = float(m.group(1))
    with open(results, "a") as f:
        f.write(json.dumps(line) + "\n")
    status = "ok" if p.returncode == 0 else f"exit {p.returncode}: {line['stderr_tail']}"
    print(f"  {tool:28s} {wall:8.3f} s wall  {line['rss_kb'] or 0:9.0f} KB  {status}")


if __name__ == "__main__":
    main()

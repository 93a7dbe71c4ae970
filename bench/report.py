#!/usr/bin/env python3
"""Renders the results of bench/compare.sh into docs/performance.md and docs/performance-scaling.svg.

Usage: report.py RESULTS_DIR DOCS_DIR
Reads RESULTS_DIR/{avg,sim,scaling,stream}.jsonl and .meta.json (whichever exist), liggghts.out and the
big snapshot's LIGGGHTS log (for the engine's own pressure tensor), and granavg's fields.csv.
"""
import csv
import json
import math
import os
import re
import statistics
import sys

ISSUE_ANCHORS = {  # issue 8, measured on this machine type when idle
    "pandas": "about 260 MB/s",
    "ovito": "about 200-300 MB/s",
    "cat x10": "several GB/s",
    "liggghts 1": 4.2e6,
    "liggghts 2": 6.4e6,
}


def load(res, section):
    path = os.path.join(res, f"{section}.jsonl")
    meta_path = os.path.join(res, f"{section}.meta.json")
    if not os.path.exists(path) or not os.path.exists(meta_path):
        return None, []
    with open(meta_path) as f:
        meta = json.load(f)
    with open(path) as f:
        rows = [json.loads(line) for line in f if line.strip()]
    return meta, rows


def section_head(res, section, title, lines):
    """The heading of `section`, and its results; where there are none, says so under it
    and returns (None, [])."""
    meta, rows = load(res, section)
    lines.append(f"## {title}")
    lines.append("")
    if meta is None:
        lines.append(f"Not measured yet (`bench/compare.sh {section}`).")
        lines.append("")
    return meta, rows


def fmt(x, digits=3):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    return f"{x:.{digits}g}"


def liggghts_pressure(data_dir):
    """sigma_ab = P_ba from the thermo line of the dump step (pv[1..6] = pxx pyy pzz pxy pxz pyz)."""
    try:
        with open(os.path.join(data_dir, "log.big")) as f:
            lines = f.readlines()
    except OSError:
        return None, None
    vals, contacts = None, None
    for k, line in enumerate(lines):
        if line.split()[:2] == ["Step", "Atoms"] and k + 1 < len(lines):
            v = lines[k + 1].split()
            if len(v) == 11:
                contacts = float(v[4])
                vals = [float(x) for x in v[5:]]
    if vals is None:
        return None, None
    xx, yy, zz, xy, xz, yz = vals
    # LIGGGHTS prints P_xy, P_xz, P_yz of its (non-symmetric) virial; sigma_yx = P_xy etc.
    return {"xx": xx, "yy": yy, "zz": zz, "yx": xy, "zx": xz, "zy": yz}, contacts


def granavg_whole_box(out_dir):
    """Mean over the equal cells of fields.csv = the whole-box value for a periodic box."""
    path = os.path.join(out_dir, "fields.csv")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return None
    out = {}
    for key in ("xx", "yy", "zz", "yx", "zx", "zy"):
        col = f"sigma_{key}"
        if col in rows[0]:
            out[key] = statistics.fmean(float(r[col]) for r in rows)
    if "nu" in rows[0]:
        out["nu"] = statistics.fmean(float(r["nu"]) for r in rows)
    out["columns"] = len(rows[0])
    out["rows"] = len(rows)
    return out


def sigma_of(report):
    s = report["sigma"]
    return {"xx": s[0][0], "yy": s[1][1], "zz": s[2][2], "yx": s[1][0], "zx": s[2][0],
            "zy": s[2][1], "nu": report.get("nu_mean")}


def by_tool(rows):
    tools = {}
    for r in rows:
        tools.setdefault(r["tool"], []).append(r)
    return tools


def measured(meta):
    """The sentence every section starts with: when, which commit (its hash and the start of
    its subject: commit subjects here run to several lines' worth), and the load."""
    commit = meta["commit"]
    if len(commit) > 90:
        commit = commit[:87].rstrip() + "..."
    return f"Measured {meta['date']}, `{commit}`; load: `{meta['uptime']}`"


def avg_section(res, data_dir, lines):
    meta, rows = section_head(res, "avg", "Averaging, end to end", lines)
    if meta is None:
        return
    nbytes = meta["bytes"]
    pressure, ncont = liggghts_pressure(data_dir)
    lines.append(f"{measured(meta)} ({meta['nproc']} cores, {meta['cpu']}).")
    lines.append("")
    lines.append(f"Input: one LIGGGHTS 3.8 snapshot from `bench/make_big_snapshot.sh`: 27 000 spheres "
                 f"and {int(ncont) if ncont else 'about 85 000'} contacts, `dump custom` (19 columns) + "
                 f"`pair/gran/local` with all 11 keywords (35 columns), `%.17g`: {nbytes / 1e6:.1f} MB. "
                 f"Work: parse both files, then volume fraction in 10×10×10 cells and the whole-box "
                 f"stress (pandas, OVITO); every field of the contract in 10×10×10 cells with slices "
                 f"weights (granavg). Each tool ran {max(len(v) for v in by_tool(rows).values())} times, "
                 f"the tools taking turns; the table gives the fastest run (least disturbed by the "
                 f"other jobs on the machine) and the median.")
    lines.append("")
    lines.append("| tool | best wall s | median wall s | MB/s (whole process) | MB/s (after imports) | CPU s | peak RSS MB | issue 8 anchor (idle machine) |")
    lines.append("|---|---|---|---|---|---|---|---|")
    tools = by_tool(rows)
    best = {}
    for tool, rs in tools.items():
        ok = [r for r in rs if r["rc"] == 0]
        if not ok:
            lines.append(f"| {tool} | failed: {rs[0]['stderr_tail']} | | | | | | |")
            continue
        walls = [r["wall"] for r in ok]
        b = min(ok, key=lambda r: r["wall"])
        best[tool] = b
        inproc = ""
        if "report" in b:
            inproc = fmt(max(r["report"]["MB_per_s"] for r in ok if "report" in r))
        lines.append(f"| {tool} | {fmt(b['wall'])} | {fmt(statistics.median(walls))} | "
                     f"{fmt(b['bytes'] / b['wall'] / 1e6)} | {inproc} | {fmt((b['user'] or 0) + (b['sys'] or 0))} | "
                     f"{fmt(b['rss_kb'] / 1024 if b['rss_kb'] else None)} | {ISSUE_ANCHORS.get(tool, '')} |")
    if meta["granavg_average"] != "ok":
        lines.append(f"| granavg average | pending: `{meta['granavg_average']}` | | | | | | at least 1 GB/s |")
    lines.append("")

    def speed(tool):
        b = best.get(tool)
        return b["bytes"] / b["wall"] if b else None

    def inproc_speed(tool):
        rs = [r for r in tools.get(tool, []) if r["rc"] == 0 and "report" in r]
        return max(r["report"]["MB_per_s"] for r in rs) * 1e6 if rs else None

    g = speed("granavg --threads 2")
    lines.append("Ratios (fastest runs). granavg is timed as a whole process; the Python tools both "
                 "as a whole process and after their imports (`import pandas`/`ovito` take 0.5–3 s "
                 "here), the second being the ratio least favourable to granavg:")
    lines.append("")
    lines.append("| ratio | measured | target |")
    lines.append("|---|---|---|")
    if g:
        for other, label in (("pandas", "granavg / pandas"), ("ovito", "granavg / OVITO")):
            o, oi = speed(other), inproc_speed(other)
            if o:
                lines.append(f"| {label} (speed) | {g / o:.2f}× whole process, {g / oi:.2f}× after imports | at least 3× |")
        def cpu(tool):
            b = best.get(tool)
            return (b["user"] or 0) + (b["sys"] or 0) if b else None

        for other, label in (("pandas", "granavg / pandas"), ("ovito", "granavg / OVITO")):
            if cpu(other) and cpu("granavg --threads 1"):
                lines.append(f"| {label} by CPU seconds (whole process, granavg `--threads 1`; "
                             f"less disturbed by the load than wall time) | "
                             f"{cpu(other) / cpu('granavg --threads 1'):.2f}× | |")
        c = speed("cat x10")
        if c:
            lines.append(f"| granavg time / `cat` time | {c / g:.1f}× | at most 10× |")
        lines.append(f"| granavg MB/s | {g / 1e6:.0f} MB/s | at least 1000 MB/s on 2 cores |")
        if cpu("granavg --threads 1"):
            lines.append(f"| granavg MB per CPU second (whole process, `--threads 1`; the rate two idle cores "
                         f"could at most double) | {nbytes / cpu('granavg --threads 1') / 1e6:.0f} MB/s | |")
            if cpu("cat x10"):
                lines.append(f"| granavg CPU seconds / `cat` CPU seconds, same bytes | "
                             f"{cpu('granavg --threads 1') / (cpu('cat x10') / 10):.1f}× | |")
        g1 = speed("granavg --threads 1")
        if g1:
            lines.append(f"| granavg 2 threads / 1 thread | {g / g1:.2f}× | |")
        gb = speed("granavg before --threads 2")
        if gb:
            lines.append(f"| granavg now / before (`--threads 2`; before = {meta.get('base_label', 'an earlier build')}) | {g / gb:.2f}× | |")
    else:
        lines.append(f"| granavg / pandas, granavg / OVITO, granavg vs `cat` | pending: granavg average is not on main yet | 3×, 3×, within 10× |")
        p, o = speed("pandas"), speed("ovito")
        if p and o:
            lines.append(f"| OVITO / pandas (speed) | {o / p:.2f}× | (for reference) |")
    lines.append("")

    # cross-check of the stress between the tools and LIGGGHTS' own pressure tensor
    checks = []
    if pressure:
        checks.append(("LIGGGHTS `compute pressure virial` (σ_ab = P_ba)", dict(pressure, nu=None)))
    for tool in ("pandas", "ovito"):
        if tool in best and "report" in best[tool]:
            checks.append((tool, sigma_of(best[tool]["report"])))
    gw = granavg_whole_box(os.path.join(data_dir, "out-avg-t2"))
    if gw and meta["granavg_average"] == "ok":
        checks.append(("granavg (mean of the 1000 cells of fields.csv)", gw))
        gw1 = granavg_whole_box(os.path.join(data_dir, "out-avg-t1"))
        if gw1:
            same = all(gw1.get(k) == gw.get(k) for k in ("xx", "yy", "zz", "yx", "zx", "zy", "nu"))
            lines.append(f"granavg `--threads 1` and `--threads 2` give {'identical' if same else 'DIFFERENT'} "
                         f"whole-box values; fields.csv has {gw['rows']} rows of {gw['columns']} columns.")
            lines.append("")
    if checks:
        lines.append("Whole-box stress (Pa) and mean volume fraction, same snapshot, each tool on its own:")
        lines.append("")
        lines.append("| source | σ_xx | σ_yy | σ_zz | σ_yx | σ_zx | σ_zy | ν |")
        lines.append("|---|---|---|---|---|---|---|---|")
        for name, s in checks:
            cells = " | ".join(fmt(s.get(k), 12) for k in ("xx", "yy", "zz", "yx", "zx", "zy"))
            lines.append(f"| {name} | {cells} | {fmt(s.get('nu'), 10)} |")
        lines.append("")


def sim_section(res, lines):
    meta, rows = section_head(res, "sim", "Simulator: couette-bench against LIGGGHTS", lines)
    if meta is None:
        return
    steps = meta["steps"]
    lines.append(f"{measured(meta)}.")
    lines.append("")
    lines.append(f"Scene `couette-bench` (2900 disks, dense, sheared). LIGGGHTS 3.8: "
                 f"`fixtures/liggghts/couette-bench/bench.sh {steps}`, its own \"Loop time\" of the "
                 f"{steps} measured steps after the compression and shear-in (32 000 steps), and the "
                 f"whole job's CPU seconds over all the steps it ran. granavg: `granavg simulate "
                 f"couette-bench --steps {steps} --threads T`, the `particle-steps/s` it prints, and "
                 f"2900 × {steps} / (user + system CPU seconds of the whole job, setup and output "
                 f"included), run once before and once after LIGGGHTS; the table gives their mean.")
    lines.append("")
    lmeta_path = os.path.join(res, "liggghts.meta.json")
    if os.path.exists(lmeta_path):
        lmeta = json.load(open(lmeta_path))
        if lmeta["date"] != meta["date"]:
            lines.append(f"**The LIGGGHTS rows come from an earlier run** ({lmeta['date']}, load: "
                         f"`{lmeta['uptime']}`), kept with `REUSE_LIGGGHTS=1` because its two-rank "
                         f"runs take many minutes on the loaded machine; the granavg rows are from "
                         f"{meta['date']}. Ratios across the two runs are less trustworthy than "
                         f"the side-by-side ones above.")
            lines.append("")
    lig = {}
    path = os.path.join(res, "liggghts.out")
    if os.path.exists(path):
        for line in open(path):
            m = re.match(r"ranks (\d): .*-> ([0-9.e+-]+) particle-steps/s; CPU (-?[0-9.]+) s -> (-?[0-9.e+-]+) particle-steps per CPU-second", line)
            if m:
                lig[int(m.group(1))] = (float(m.group(2)), float(m.group(4)))
    # bench.sh's CPU figure subtracts two jobs' CPU times, each dominated by 32000 preparation
    # steps, which the load makes noisy (it can come out negative). Steadier: the whole job's
    # CPU seconds over all the steps it ran (the preparation's looser packing makes this
    # favourable to LIGGGHTS).
    for n in (1,):
        tpath = os.path.join(res, "liggghts", f"time.{n}.{steps}")
        lpath = os.path.join(res, "liggghts", f"log.{n}.{steps}")
        if n in lig and os.path.exists(tpath) and os.path.exists(lpath):
            cpu = sum(float(v) for v in open(tpath).read().split()[:2])
            total = sum(int(m.group(1)) for m in
                        re.finditer(r"Loop time of \S+ on \d+ procs for (\d+) steps", open(lpath).read()))
            if cpu > 0 and total > 0:
                lig[n] = (lig[n][0], 2900 * total / cpu, lig[n][1])
    lines.append("| run | particle-steps/s (wall) | particle-steps per CPU-second | issue 8 anchor (idle) |")
    lines.append("|---|---|---|---|")
    for n in (1, 2):
        if n in lig:
            if n == 1 and len(lig[n]) == 3:
                cpu = f"{lig[n][1]:.3g} (whole job; bench.sh's difference of two jobs: {lig[n][2]:.3g})"
            elif n == 1:
                cpu = f"{lig[n][1]:.3g}"
            else:
                cpu = f"not meaningful (2 ranks busy-wait on an oversubscribed machine; bench.sh gives {lig[n][1]:.3g})"
            lines.append(f"| LIGGGHTS {n} rank{'s' if n > 1 else ''} | {lig[n][0]:.3g} | {cpu} | {ISSUE_ANCHORS[f'liggghts {n}']:.2g} |")
        else:
            lines.append(f"| LIGGGHTS {n} rank{'s' if n > 1 else ''} | failed, see results/liggghts.out | | |")
    gs = {}
    for t in (1, 2):
        rs = [r for r in rows if r["tool"].startswith(f"granavg --threads {t}") and r["rc"] == 0
              and "particle_steps_per_s" in r]
        if rs:
            wall = statistics.fmean(r["particle_steps_per_s"] for r in rs)
            cpu = statistics.fmean(2900 * steps / ((r["user"] or 0) + (r["sys"] or 0)) for r in rs)
            spread = ", ".join(f"{r['particle_steps_per_s']:.3g}" for r in rs)
            gs[t] = (wall, cpu)
            lines.append(f"| granavg {t} thread{'s' if t > 1 else ''} | {wall:.3g} (runs: {spread}) | {cpu:.3g} | |")
        elif meta["granavg_simulate"] != "ok":
            lines.append(f"| granavg {t} thread{'s' if t > 1 else ''} | pending: `{meta['granavg_simulate']}` | | |")
    lines.append("")
    if gs and lig:
        lines.append("| ratio | wall | CPU-second | target |")
        lines.append("|---|---|---|---|")
        for t in (1, 2):
            if t in gs and t in lig:
                cpu = f"{gs[t][1] / lig[t][1]:.2f}×" if t == 1 else "n/a"
                lines.append(f"| granavg {t} thread{'s' if t > 1 else ''} / LIGGGHTS {t} rank{'s' if t > 1 else ''} | "
                             f"{gs[t][0] / lig[t][0]:.2f}× | {cpu} | at least 3× |")
        lines.append("")
    # What the profile showed and what was done about it (kept by hand, next to the numbers).
    notes = os.path.join(os.path.dirname(os.path.abspath(__file__)), "performance-sim-notes.md")
    if os.path.exists(notes):
        lines += open(notes).read().rstrip().splitlines() + [""]


SERIES = (("particles", "tiling factor (27k particles and 86k contacts each)"),
          ("contacts", "contact rows, quarters of 86k (27k particles)"),
          ("volumes", "volumes (cells)"),
          ("snapshots", "snapshots (70 MB each)"))


def scaling_section(res, docs, lines):
    meta, rows = section_head(res, "scaling", "Scaling", lines)
    if meta is None:
        return
    lines.append(f"{measured(meta)}. "
                 f"Inputs cut from the big snapshot by `bench/scale_inputs.py`: the periodic box tiled "
                 f"1, 2, 4 times (the whole-box stress is unchanged, which the pandas run confirms), "
                 f"1–4 quarters of the contact rows, 1–8 copies of the snapshot at successive TIMESTEPs; "
                 f"volumes 1–40³ cells. One run per point, the tools taking turns.")
    if meta["granavg_average"] != "ok":
        lines.append("")
        lines.append(f"granavg rows pending: `granavg average` answers `{meta['granavg_average']}`; "
                     "pandas is measured for reference.")
    lines.append("")
    lines.append("Times are CPU seconds (user + system) of the whole process, start-up and output files "
                 "included; the wall time is given next to them. granavg ran with the default thread "
                 "count (2).")
    lines.append("")
    pts, walls = {}, {}
    for r in rows:
        tool, series, x = r["tool"].split("|")
        if r["rc"] != 0:
            continue
        # CPU seconds of the whole process (user + system): on this shared machine a process's
        # wall time was up to 10x its CPU time, and then measures the other jobs more than the tool
        cpu = (r.get("user") or 0) + (r.get("sys") or 0)
        pts.setdefault((tool, series), []).append((float(x), cpu if cpu > 0 else r["wall"], r["bytes"], r.get("rss_kb")))
        walls.setdefault((tool, series, float(x)), []).append(r["wall"])
    def best(tool, series):
        b = {}
        for x, t, nb, rss in pts.get((tool, series), []):
            if x not in b or t < b[x][0]:
                b[x] = (t, nb, rss)
        return b

    lines.append("| series | x | MB | granavg CPU s | granavg wall s | granavg peak RSS MB | pandas CPU s | pandas wall s | pandas peak RSS MB | pandas / granavg (CPU s) |")
    lines.append("|---|---|---|---|---|---|---|---|---|---|")
    fits = []
    streaming = {}
    for series, _ in SERIES:
        g, p = best("granavg", series), best("pandas", series)
        for x in sorted(set(g) | set(p)):
            mb = (g.get(x) or p.get(x))[1] / 1e6
            gt, pt = g.get(x), p.get(x)
            def wall(tool):
                w = walls.get((tool, series, x))
                return fmt(min(w)) if w else ""
            cells = [fmt(gt[0]) if gt else "", wall("granavg"), fmt(gt[2] / 1024 if gt and gt[2] else None) if gt else "",
                     fmt(pt[0]) if pt else "", wall("pandas"), fmt(pt[2] / 1024 if pt and pt[2] else None) if pt else "",
                     f"{pt[0] / gt[0]:.2f}" if gt and pt else ""]
            lines.append(f"| {series} | {x:g} | {mb:.0f} | " + " | ".join(cells) + " |")
        for tool, b in (("granavg", g), ("pandas", p)):
            if len(b) >= 3:
                xs = sorted(b)
                ts = [b[x][0] for x in xs]
                rs = [b[x][2] or 0 for x in xs]
                mx, mt = statistics.fmean(xs), statistics.fmean(ts)
                slope = sum((x - mx) * (t - mt) for x, t in zip(xs, ts)) / sum((x - mx) ** 2 for x in xs)
                icpt = mt - slope * mx
                dev = max(abs(t - (icpt + slope * x)) / t for x, t in zip(xs, ts))
                rslope = (rs[-1] - rs[0]) / (xs[-1] - xs[0]) / 1024
                fits.append(f"| {series} | {tool} | {icpt:.3g} | {slope:.3g} | {100 * dev:.0f}% | {rslope:.3g} |")
                if series == "snapshots" and slope > 0:
                    streaming[tool] = b[xs[0]][1] / xs[0] / slope / 1e6
    lines.append("")
    if fits:
        lines.append("A straight line t = a + b·x (t in CPU seconds) through each series (least squares; a holds the start-up, "
                     "the imports for pandas, and the parse where x does not grow the input); "
                     "the largest deviation of a point from the line, and the growth of the peak RSS per unit of x:")
        lines.append("")
        lines.append("| series | tool | a (s) | b (s per unit of x) | largest deviation | RSS MB per unit of x |")
        lines.append("|---|---|---|---|---|---|")
        lines += fits
        lines.append("")
    if streaming:
        lines.append("Streaming rate (the slope of the snapshots series: what each further snapshot of the "
                     "same size costs, start-up, imports and the output files excluded), in MB of dump text "
                     "per CPU second: " +
                     ", ".join(f"{tool} {v:.0f} MB/s" for tool, v in streaming.items()) + ".")
        lines.append("")
    if plot(pts, os.path.join(docs, "performance-scaling.svg")):
        lines.append("![time against size, per series](performance-scaling.svg)")
        lines.append("")


def plot(pts, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        # Fixed element ids: the same results give the same bytes, not a diff per rendering.
        matplotlib.rcParams["svg.hashsalt"] = "granavg"
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    fig, axes = plt.subplots(1, 4, figsize=(16, 4))
    for ax, (series, label) in zip(axes, SERIES):
        for tool, style in (("granavg", "o-"), ("pandas", "s--")):
            ps = sorted(pts.get((tool, series), []))
            if not ps:
                continue
            best = {}
            for x, t, _, _ in ps:
                best[x] = min(t, best.get(x, t))
            xs = sorted(best)
            ts = [best[x] for x in xs]
            ax.plot(xs, ts, style, label=tool)
            if len(xs) >= 2:
                mx, mt = sum(xs) / len(xs), sum(ts) / len(ts)
                b = sum((x - mx) * (t - mt) for x, t in zip(xs, ts)) / sum((x - mx) ** 2 for x in xs)
                ax.plot(xs, [mt + b * (x - mx) for x in xs], ":", color="gray", linewidth=0.8)
        if series == "volumes":
            ax.set_xscale("log")
            ax.set_yscale("log")
        else:
            ax.set_xlim(left=0)
            ax.set_ylim(bottom=0)
        ax.set_xlabel(label)
        ax.set_ylabel("CPU s (user + system)")
        ax.set_title(series)
        ax.legend(fontsize=8)
    fig.suptitle("granavg average and the pandas pipeline: CPU time against size (dotted: least-squares line a + b x)")
    fig.tight_layout()
    fig.savefig(path, format="svg", metadata={"Date": None})
    plt.close(fig)
    return True


def stream_section(res, lines):
    meta, rows = section_head(res, "stream", "Averaging a series (streaming)", lines)
    if meta is None:
        return
    nbytes = meta["bytes"]
    lines.append(f"{measured(meta)}.")
    lines.append("")
    lines.append(f"Input: {meta['snapshots']} copies of the big snapshot at successive TIMESTEPs, one "
                 f"file per snapshot (`bench/scale_inputs.py ... snapshots:64`): {nbytes / 1e9:.2f} GB, "
                 f"in the page cache. Work: every field in 10×10×10 cells with slices weights, "
                 f"averaged over all snapshots. fields.csv at 1 and 2 threads: "
                 f"{'identical' if meta.get('same_fields_t1_t2') else '**different**'}.")
    lines.append("")
    lines.append("| tool | best wall s | median wall s | GB/s (best) | × cat (best) | CPU s | peak RSS MB |")
    lines.append("|---|---|---|---|---|---|---|")
    tools = by_tool([r for r in rows if r["rc"] == 0])
    cat = min((r["wall"] for r in tools.get("cat", [])), default=None)
    for tool, rs in tools.items():
        walls = sorted(r["wall"] for r in rs)
        best = walls[0]
        med = statistics.median(walls)
        cpu = min((r.get("user") or 0) + (r.get("sys") or 0) for r in rs)
        known = [r["rss_kb"] for r in rs if r.get("rss_kb")]
        rss = fmt(max(known) / 1e3, 3) if known else "n/a"
        ratio = best / cat if cat else None
        label = tool if tool != "granavg before --threads 2" else f"{tool} ({meta.get('base_label', 'an earlier build')})"
        lines.append(f"| {label} | {best:.3f} | {med:.3f} | {nbytes / best / 1e9:.2f} | "
                     f"{fmt(ratio)} | {cpu:.2f} | {rss} |")
    lines.append("")


def kept_section(docs, title):
    """The section `## title` of the current docs/performance.md, as it stands, or None."""
    try:
        text = open(os.path.join(docs, "performance.md")).read().splitlines()
    except OSError:
        return None
    out, inside = [], False
    for line in text:
        if line.startswith("## "):
            if inside:
                break
            inside = line[3:].strip() == title
        if inside:
            out.append(line)
    return out or None


def section_or_kept(fn, res, section, docs, title, lines, *args):
    """Renders `section` from its results; where this machine has none (another helper or
    session measured it), keeps that section of the current page instead of dropping it."""
    if load(res, section)[0] is None:
        kept = kept_section(docs, title)
        if kept is not None:
            lines += kept
            if lines[-1] != "":
                lines.append("")
            return
    fn(*args)


def main():
    res, docs = sys.argv[1:3]
    data_dir = os.path.dirname(os.path.abspath(res))
    if sys.argv[3:5] == ["--only", "sim"]:
        # Renew only the simulator section of the existing page: the other sections stay as
        # they were measured (possibly in another checkout, whose results are not here).
        page = os.path.join(docs, "performance.md")
        old = open(page).read().split("\n")
        start = next(i for i, l in enumerate(old) if l.startswith("## Simulator"))
        end = next((i for i in range(start + 1, len(old)) if old[i].startswith("## ")), len(old))
        lines = []
        sim_section(res, lines)
        with open(page, "w") as f:
            f.write("\n".join(old[:start] + lines + old[end:]).rstrip() + "\n")
        return
    lines = ["# Performance", "",
             "Written by `bench/compare.sh` (issue 8); re-run it to refresh this page. The machine "
             "has 2 cores and is shared by several jobs, so absolute times drift: every ratio below "
             "compares tools measured side by side in one run, and each section says the load it "
             "ran under. Scratch data (the big snapshot, scaled inputs, raw results as JSON lines) "
             "lives in `target/bench-data/`, never committed.", ""]
    section_or_kept(avg_section, res, "avg", docs, "Averaging, end to end", lines, res, data_dir, lines)
    section_or_kept(sim_section, res, "sim", docs, "Simulator: couette-bench against LIGGGHTS", lines, res, lines)
    section_or_kept(stream_section, res, "stream", docs, "Averaging a series (streaming)", lines, res, lines)
    section_or_kept(scaling_section, res, "scaling", docs, "Scaling", lines, res, docs, lines)
    notes = os.path.join(os.path.dirname(os.path.abspath(__file__)), "performance-notes.md")
    if os.path.exists(notes):
        lines += open(notes).read().rstrip().splitlines() + [""]
    with open(os.path.join(docs, "performance.md"), "w") as f:
        f.write("\n".join(lines).rstrip() + "\n")


if __name__ == "__main__":
    main()

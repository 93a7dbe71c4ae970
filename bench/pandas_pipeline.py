#!/usr/bin/env python3
"""What users do today without granavg (issue 8): pandas.

Reads LIGGGHTS `dump custom` particle snapshots and `pair/gran/local` `dump local` contact
snapshots (35 columns, all 11 keywords) with `pandas.read_csv`, then computes
  - a volume-fraction histogram in NX x NY x NZ cells of the box, centre weights (each sphere's
    whole volume goes to the cell holding its centre);
  - the whole-box static stress sigma_ab = -(1/V) sum_p sum_c f_a l_b (compression positive),
    with l = contact point - particle centre (minimum image), which over a periodic box equals
    LIGGGHTS' `compute pressure ... virial` transposed.

Prints one JSON line: bytes read, seconds (parse + compute, after `import pandas`), MB/s, the
stress and the histogram's mean, so that compare.sh can cross-check granavg's numbers.

Usage: pandas_pipeline.py --particles P1 [P2 ...] --contacts C1 [C2 ...] [--bins 10,10,10]
Each file holds one snapshot (LIGGGHTS writes one per file with `dump.*`); the files pair in order.
"""
import argparse
import json
import os
import sys
import time

import numpy as np
import pandas as pd

# 1-based columns of pair/gran/local with all keywords (fixtures/liggghts/COLUMNS.md)
C_POS1 = slice(0, 3)
C_POS2 = slice(3, 6)
C_ID1, C_ID2 = 12, 13
C_FORCE = slice(15, 18)
C_CP = slice(32, 35)


def read_header(path):
    """The 9 ITEM lines of a one-snapshot LAMMPS/LIGGGHTS dump: count, box, column names."""
    with open(path) as f:
        head = [next(f) for _ in range(9)]
    if not head[0].startswith("ITEM: TIMESTEP"):
        sys.exit(f"{path}:1: expected ITEM: TIMESTEP")
    count = int(head[3])
    box = np.array([[float(v) for v in head[k].split()[:2]] for k in (5, 6, 7)])
    names = head[8].split()[2:]
    return count, box, names


def read_snapshot(path):
    count, box, names = read_header(path)
    # LIGGGHTS ends every row with a space, so sep=" " sees one empty column more: usecols drops
    # it. sep=" " is the fastest path of pandas' C engine (sep=r"\s+" took 2.5x longer here).
    df = pd.read_csv(path, sep=" ", skiprows=9, nrows=count, header=None, names=names,
                     usecols=range(len(names)), engine="c")
    if len(df) != count:
        sys.exit(f"{path}: expected {count} rows, got {len(df)}")
    return df, box


def average(particles, contacts, bins):
    nbins = np.array(bins)
    stress_sum = np.zeros((3, 3))
    nu_sum = np.zeros(int(np.prod(nbins)))
    volume = None
    for ppath, cpath in zip(particles, contacts):
        p, box = read_snapshot(ppath)
        c, _ = read_snapshot(cpath)
        lo, length = box[:, 0], box[:, 1] - box[:, 0]
        volume = float(np.prod(length))

        # volume histogram, centre weights; dump custom x may lie slightly outside the box
        x = p[["x", "y", "z"]].to_numpy()
        cell = np.floor((x - lo) / length * nbins).astype(np.int64) % nbins
        flat = (cell[:, 0] * nbins[1] + cell[:, 1]) * nbins[2] + cell[:, 2]
        vol_p = 4.0 / 3.0 * np.pi * p["radius"].to_numpy() ** 3
        nu_sum += np.bincount(flat, weights=vol_p, minlength=nu_sum.size) / (volume / nbins.prod())

        # whole-box stress: both particles of every contact, l from each centre to the
        # contact point (which LIGGGHTS writes next to particle 1, unwrapped)
        cv = c.to_numpy()
        x1, x2, f1, cp = cv[:, C_POS1], cv[:, C_POS2], cv[:, C_FORCE], cv[:, C_CP]
        d = x2 - x1
        d -= length * np.round(d / length)
        l1 = cp - x1
        l2 = cp - (x1 + d)
        stress_sum += -(f1.T @ l1 - f1.T @ l2) / volume
    n = len(particles)
    return stress_sum / n, nu_sum / n


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", nargs="+", required=True)
    ap.add_argument("--contacts", nargs="+", required=True)
    ap.add_argument("--bins", default="10,10,10")
    a = ap.parse_args()
    if len(a.particles) != len(a.contacts):
        sys.exit("need as many contact files as particle files")
    bins = [int(b) for b in a.bins.split(",")]
    nbytes = sum(os.path.getsize(f) for f in a.particles + a.contacts)
    t0 = time.perf_counter()
    stress, nu = average(a.particles, a.contacts, bins)
    dt = time.perf_counter() - t0
    print(json.dumps({
        "tool": "pandas " + pd.__version__,
        "bytes": nbytes,
        "seconds": dt,
        "MB_per_s": nbytes / dt / 1e6,
        "snapshots": len(a.particles),
        "sigma": stress.tolist(),
        "nu_mean": float(nu.mean()),
    }))


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""What users do today without granavg (issue 8): OVITO 3.17 (`pip install ovito`), headless.

The particles come from a LIGGGHTS `dump custom` file (OVITO's LAMMPS dump reader maps id, type,
x y z, vx.., fx.., omegax.., radius, mass by name); the contacts from the `pair/gran/local`
`dump local` file (35 columns) through `LoadTrajectoryModifier` as bonds (id1, id2 -> topology;
force on id1 and contact point as bond properties). Then
  - `SpatialBinningModifier` (SumVol of 4/3 pi r^3) in NX x NY x NZ cells: the volume fraction,
    centre weights;
  - the whole-box static stress sigma_ab = -(1/V) sum_p sum_c f_a l_b from the bond arrays with
    numpy (l = contact point - particle centre, minimum image).

Prints one JSON line like pandas_pipeline.py: seconds (pipeline evaluation + stress, after the
imports), MB/s, the stress and the mean volume fraction.

Usage: ovito_pipeline.py --particles P1 [P2 ...] --contacts C1 [C2 ...] [--bins 10,10,10]
"""
import argparse
import json
import os
import sys
import time

import numpy as np
import ovito
from ovito.io import import_file
from ovito.modifiers import (ComputePropertyModifier, LoadTrajectoryModifier,
                             SpatialBinningModifier)

# 0-based columns of pair/gran/local with all keywords (fixtures/liggghts/COLUMNS.md)
CONTACT_COLUMNS = [None] * 35
CONTACT_COLUMNS[12] = "Particle Identifiers.1"
CONTACT_COLUMNS[13] = "Particle Identifiers.2"
# OVITO refuses components (".X") of user-defined bond properties: scalar names instead
CONTACT_COLUMNS[15:18] = ["fx", "fy", "fz"]
CONTACT_COLUMNS[32:35] = ["cpx", "cpy", "cpz"]


def one_snapshot(ppath, cpath, bins):
    pipe = import_file(ppath)
    traj = LoadTrajectoryModifier()
    traj.source.load(cpath, columns=CONTACT_COLUMNS)
    pipe.modifiers.append(traj)
    pipe.modifiers.append(ComputePropertyModifier(output_property="Vol",
                                                  expressions=["4/3*pi*Radius^3"]))
    pipe.modifiers.append(SpatialBinningModifier(
        property="Vol", direction=SpatialBinningModifier.Direction.XYZ, bin_count=tuple(bins),
        reduction_operation=SpatialBinningModifier.Operation.SumVol))
    data = pipe.compute()

    nu = np.asarray(data.grids["binning"]["Vol"], dtype=np.float64)
    cell = np.asarray(data.cell[...])
    length = np.diag(cell[:, :3])
    volume = float(np.prod(length))
    x = np.asarray(data.particles.positions)
    bonds = data.particles.bonds
    top = np.asarray(bonds.topology)
    f1 = np.column_stack([np.asarray(bonds[k]) for k in ("fx", "fy", "fz")])
    cp = np.column_stack([np.asarray(bonds[k]) for k in ("cpx", "cpy", "cpz")])

    def minimg(d):
        return d - length * np.round(d / length)

    l1 = minimg(cp - x[top[:, 0]])
    l2 = minimg(cp - x[top[:, 1]])
    sigma = -(f1.T @ l1 - f1.T @ l2) / volume
    return sigma, nu, bonds.count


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
    sigma = np.zeros((3, 3))
    nu_mean = 0.0
    for ppath, cpath in zip(a.particles, a.contacts):
        s, nu, _ = one_snapshot(ppath, cpath, bins)
        sigma += s
        nu_mean += nu.mean()
    n = len(a.particles)
    dt = time.perf_counter() - t0
    print(json.dumps({
        "tool": "ovito " + ".".join(map(str, ovito.version)),
        "bytes": nbytes,
        "seconds": dt,
        "MB_per_s": nbytes / dt / 1e6,
        "snapshots": n,
        "sigma": (sigma / n).tolist(),
        "nu_mean": nu_mean / n,
    }))


if __name__ == "__main__":
    main()

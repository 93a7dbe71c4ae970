#!/usr/bin/env python3
"""Scaled inputs for the scaling table of docs/performance.md, cut from the big LIGGGHTS snapshot.

  tile NX NY NZ  : the periodic box repeated NX x NY x NZ times (particles and contacts both grow;
                   every contact keeps its partner, across the new replicas where it crossed a
                   periodic boundary, so the whole-box stress and volume fraction are unchanged)
  contacts Q     : the same particles with Q/4 of the contact rows (rows i with i % 4 < Q)
  snapshots K    : K copies of the snapshot at TIMESTEPs 4001, 5001, ... (one file each)

Numbers that move are written with repr() (shortest round trip); all others keep their text.
Usage: scale_inputs.py PARTICLES CONTACTS OUT_DIR [tile:2,1,1] [contacts:2] [snapshots:4] ...
Writes OUT_DIR/<name>/particles.* and OUT_DIR/<name>/contacts.*, one pair per snapshot.
"""
import os
import sys

# 0-based columns of pair/gran/local with all keywords (fixtures/liggghts/COLUMNS.md)
POS1, POS2, ID1, ID2, PERIODIC, CP = 0, 3, 12, 13, 14, 32


def read(path):
    with open(path) as f:
        head = [next(f) for _ in range(9)]
        rows = [line.split() for line in f]
    return head, rows


def box_of(head):
    return [tuple(float(v) for v in head[k].split()[:2]) for k in (5, 6, 7)]


def with_box(head, box, count=None, timestep=None):
    head = list(head)
    if timestep is not None:
        head[1] = f"{timestep}\n"
    if count is not None:
        head[3] = f"{count}\n"
    for k, (lo, hi) in zip((5, 6, 7), box):
        head[k] = f"{lo!r} {hi!r}\n"
    return head


def write(path, head, rows):
    with open(path, "w") as f:
        f.writelines(head)
        f.writelines(" ".join(r) + " \n" for r in rows)


def tile(ph, prows, ch, crows, n):
    box = box_of(ph)
    length = [hi - lo for lo, hi in box]
    cols = ph[8].split()[2:]
    ix = [cols.index(c) for c in ("x", "y", "z")]
    iid = cols.index("id")
    m = max(int(r[iid]) for r in prows)
    reps = [(a, b, c) for a in range(n[0]) for b in range(n[1]) for c in range(n[2])]
    index = {rep: k for k, rep in enumerate(reps)}

    def shifted(text, d, a):
        return repr(float(text) + a * length[d]) if a else text

    pout = []
    for rep in reps:
        k = index[rep]
        for r in prows:
            r = list(r)
            r[iid] = str(int(r[iid]) + k * m)
            for d in range(3):
                # dump custom x is not wrapped between re-neighbourings, the contact file's pos
                # is: wrap first, so that a replica's particle and its contacts agree
                x = float(r[ix[d]])
                lo = box[d][0]
                if not lo <= x < lo + length[d]:
                    r[ix[d]] = repr(x - length[d] * ((x - lo) // length[d]))
                r[ix[d]] = shifted(r[ix[d]], d, rep[d])
            pout.append(r)
    cout = []
    for rep in reps:
        k = index[rep]
        for r in crows:
            r = list(r)
            partner, crosses = [], False
            for d in range(3):
                # the partner's image next to particle 1 is x2 + s L, so it sits in replica a + s
                s = -round((float(r[POS2 + d]) - float(r[POS1 + d])) / length[d])
                a2 = (rep[d] + s) % n[d]
                crosses = crosses or not 0 <= rep[d] + s < n[d]
                partner.append(a2)
                r[POS1 + d] = shifted(r[POS1 + d], d, rep[d])
                r[POS2 + d] = shifted(r[POS2 + d], d, a2)
                r[CP + d] = shifted(r[CP + d], d, rep[d])
            r[ID1] = str(int(float(r[ID1])) + k * m)
            r[ID2] = str(int(float(r[ID2])) + index[tuple(partner)] * m)
            r[PERIODIC] = "1" if crosses else "0"
            cout.append(r)
    nbox = [(lo, lo + n[d] * length[d]) for d, (lo, _) in enumerate(box)]
    return (with_box(ph, nbox, len(pout)), pout, with_box(ch, nbox, len(cout)), cout)


def main():
    ppath, cpath, out = sys.argv[1:4]
    ph, prows = read(ppath)
    ch, crows = read(cpath)
    ts0 = int(ph[1])
    for spec in sys.argv[4:]:
        kind, arg = spec.split(":")
        name = f"{kind}-{arg.replace(',', 'x')}"
        d = os.path.join(out, name)
        os.makedirs(d, exist_ok=True)
        snaps = 1
        if kind == "tile":
            n = [int(v) for v in arg.split(",")]
            h1, r1, h2, r2 = tile(ph, prows, ch, crows, n)
        elif kind == "contacts":
            q = int(arg)
            r2 = [r for i, r in enumerate(crows) if i % 4 < q]
            h1, r1, h2 = ph, prows, with_box(ch, box_of(ch), len(r2))
        elif kind == "snapshots":
            snaps = int(arg)
            h1, r1, h2, r2 = ph, prows, ch, crows
        else:
            sys.exit(f"unknown series {kind}")
        for s in range(snaps):
            ts = ts0 + 1000 * s
            write(os.path.join(d, f"particles.{ts}"), with_box(h1, box_of(h1), timestep=ts), r1)
            write(os.path.join(d, f"contacts.{ts}"), with_box(h2, box_of(h2), timestep=ts), r2)
        print(f"{d}: {len(r1)} particles, {len(r2)} contacts, {snaps} snapshot(s)")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Window means of probe columns, side by side for several runs: the noisy
load probes (fluid_force_x/_y, fluid_moment) read as a history.

Usage: python3 tools/probe_windows.py COLUMN[,COLUMN...] T0 T1 WINDOW RUN_PROBES.csv [RUN_PROBES.csv ...]
Example: python3 tools/probe_windows.py ux_top_right,fx_obstacle,m_root 0.13 0.26 0.01 runs/a/dam_break_elastic_obstacle_probes.csv runs/b/dam_break_elastic_obstacle_probes.csv
Columns are matched by the probe name that starts each CSV header.
"""
import csv
import sys

cols, t0, t1, win, files = sys.argv[1].split(','), float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), sys.argv[5:]
runs = []
for f in files:
    with open(f) as fh:
        # headers are 'name: quantity at x=X y=Y' (time first)
        head = next(csv.reader(fh))
        names = [h.split(':')[0] for h in head]
        idx = []
        for c in cols:
            if c not in names:
                sys.exit(f"{f}: no column {c!r} (has {', '.join(names[1:])})")
            idx.append(names.index(c))
        data = [[float(v) for v in line.split(',')] for line in fh if line.strip()]
    runs.append((data, idx))
print('window [s]'.ljust(14) + ''.join(f'{c} ({k})'.rjust(22) for c in cols for k in range(len(files))))
n = int(round((t1 - t0) / win))
for w in range(n):
    a, b = t0 + w * win, t0 + (w + 1) * win
    cells = []
    for j in range(len(cols)):
        for data, idx in runs:
            vals = [r[idx[j]] for r in data if a <= r[0] < b]
            cells.append(f'{sum(vals) / len(vals):.4g}' if vals else '-')
    print(f'{a:.3f}-{b:.3f}'.ljust(14) + ''.join(c.rjust(22) for c in cells))

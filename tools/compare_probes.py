#!/usr/bin/env python3
"""Two runs' probe curves side by side: for each column, both peaks (largest
magnitude), the largest and the RMS difference, each as a share of the
reference run's peak, over the rows both have (up to T_MAX if given).

Usage: python3 tools/compare_probes.py REFERENCE_probes.csv OTHER_probes.csv [T_MAX] [COLUMN,...]
Example: python3 tools/compare_probes.py runs/tl/elastic_gate_probes.csv runs/fe/elastic_gate_probes.csv 0.4 ux,uy
Columns are matched by the probe name that starts each CSV header; by
default the first two after time. The two runs must share their probe times.
Plain Python (no numpy).
"""
import csv
import sys


def load(path):
    with open(path) as f:
        r = csv.reader(f)
        head = next(r)
        return [h.split(':')[0] for h in head], [[float(v) for v in row] for row in r if row]


ref_path, other_path = sys.argv[1], sys.argv[2]
t_max = float(sys.argv[3]) if len(sys.argv) > 3 else float('inf')
names, a = load(ref_path)
names_b, b = load(other_path)
cols = sys.argv[4].split(',') if len(sys.argv) > 4 else names[1:3]
n = min(len(a), len(b))
a, b = a[:n], b[:n]
rows = [k for k in range(n) if a[k][0] <= t_max]
if not rows:
    sys.exit(f"no rows at or before t = {t_max}")
for k in rows:
    if abs(a[k][0] - b[k][0]) > 1e-9:
        sys.exit(f"row {k}: t = {a[k][0]} in {ref_path} but {b[k][0]} in {other_path}: the runs' probe times differ")
for c in cols:
    if c not in names or c not in names_b:
        sys.exit(f"no column {c!r} in both files (have {names[1:]})")
    i, j = names.index(c), names_b.index(c)
    pa = max(abs(a[k][i]) for k in rows)
    pb = max(abs(b[k][j]) for k in rows)
    d = [abs(a[k][i] - b[k][j]) for k in rows]
    rms = (sum(v * v for v in d) / len(d)) ** 0.5
    print(f"{c}: peak {pa:.6g} (reference), {pb:.6g} ({100 * (pb / pa - 1):+.2f} %); largest difference {100 * max(d) / pa:.2f} % of the reference's peak, RMS {100 * rms / pa:.2f} %; {len(rows)} rows to t = {a[rows[-1]][0]}")

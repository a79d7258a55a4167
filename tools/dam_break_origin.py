#!/usr/bin/env python3
"""The dam-break front against Martin & Moyce 1952 with the experiment's time
origin shifted, and the late slope, which no shift changes.

Usage: python3 tools/dam_break_origin.py RUN/dam_break_probes.csv [RUN2/dam_break_probes.csv ...]

The experiment's time origin, the instant the column was released, is
uncertain by about T = 0.1-0.2 (T = t sqrt(2 g / a)). If the experiment's clock started early by s, its front Z_exp(T)
is the released flow's Z(T - s). For each run this prints the RMS of
Z_ours(T - s) - Z_exp(T) over the experiment's points for s = 0 to 0.25,
and the slope dZ/dT fitted over T >= 1.9 for ours and for the experiment,
up to the experiment's last point inside the 4 a tank.
"""
import sys

REF = "cases/reference/martin_moyce1952_n2_2_a2.25in.tsv"
SCALE = (2 * 9.8 / 1.0) ** 0.5  # sqrt(2 g / a), a = 1 m as in cases/dam_break.toml
SHIFTS = [0.0, 0.05, 0.1, 0.15, 0.2, 0.25]
LATE = 1.9
# The tank is 4 a wide: experiment points past Z = 3.9 are beyond its far wall.
Z_WALL = 3.9


def rows(path):
    out = []
    for line in open(path):
        if line.startswith("#") or not line.strip() or line[0].isalpha():
            continue
        out.append([float(v) for v in line.replace(",", " ").split()])
    return out


def interp(ts, vs, t):
    if t <= ts[0]:
        return vs[0]
    for k in range(1, len(ts)):
        if ts[k] >= t:
            w = (t - ts[k - 1]) / (ts[k] - ts[k - 1])
            return vs[k - 1] + w * (vs[k] - vs[k - 1])
    return vs[-1]


def slope(points, end):
    pts = [(t, z) for t, z in points if LATE <= t <= end]
    n = len(pts)
    if n < 2:
        return float("nan")
    mt, mz = sum(t for t, _ in pts) / n, sum(z for _, z in pts) / n
    return sum((t - mt) * (z - mz) for t, z in pts) / sum((t - mt) ** 2 for t, _ in pts)


ref = [(r[0], r[1]) for r in rows(REF)]
print(f"experiment: {len(ref)} points, T {ref[0][0]} to {ref[-1][0]}")
print("run".ljust(48) + "".join(f"RMS s={s:<5}" for s in SHIFTS) + f"  late slope dZ/dT (ours, experiment) over T in [{LATE}, end]")
for f in sys.argv[1:]:
    data = rows(f)
    ts, zs = [r[0] * SCALE for r in data], [r[1] for r in data]
    cells = []
    for s in SHIFTS:
        used = [(t, z) for t, z in ref if ts[0] <= t - s <= ts[-1]]
        rms = (sum((interp(ts, zs, t - s) - z) ** 2 for t, z in used) / len(used)) ** 0.5
        cells.append(f"{rms:<11.3f}")
    end = min(ts[-1], max(t for t, z in ref if z < Z_WALL))
    print(f[-48:].ljust(48) + "".join(cells) + f"  {slope(list(zip(ts, zs)), end):.3f}, {slope(ref, end):.3f} (T <= {end:.2f})")

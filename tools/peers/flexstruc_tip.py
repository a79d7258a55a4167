"""The tip displacement of a DualSPHysics FlexStruc plate, from a run's
particle CSVs (`-sv:csv`): the mean displacement of the plate's particles at
its top nearest the probe's x, against time (from RunPARTs.csv), written as
a whitespace-separated file that a cosim probe can take as a reference.

    python3 tools/peers/flexstruc_tip.py RUNDIR X_TIP Y_TOP OUT.tsv [LABEL]

RUNDIR is the solver's output directory (data/PartCsv_*.csv, RunPARTs.csv).
The plate's top row is taken at Y_TOP (its particles' centres), and the two
particles of that row nearest X_TIP (either side of a plate an even number of
particles thick) are followed by their Idp.
"""
import glob
import os
import sys


def parts(run):
    """(time, path) of each particle file, in order."""
    times = {}
    with open(os.path.join(run, "RunPARTs.csv")) as f:
        next(f)
        for line in f:
            c = line.split(";")
            if len(c) > 1:
                times[int(c[0])] = float(c[1])
    for path in sorted(glob.glob(os.path.join(run, "data", "PartCsv_*.csv"))):
        k = int(os.path.basename(path)[8:12])
        if k in times:
            yield times[k], path


def read(path):
    """Idp -> (x, z) of every particle."""
    out = {}
    with open(path) as f:
        next(f)
        for line in f:
            c = line.split(";")
            if len(c) > 8:
                out[int(c[3])] = (float(c[0]), float(c[2]))
    return out


def main():
    run, x_tip, y_top, dest = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
    label = sys.argv[5] if len(sys.argv) > 5 else "DualSPHysics 5.4 FlexStruc"
    series = list(parts(run))
    first = read(series[0][1])
    row = [(abs(p[0] - x_tip), i) for i, p in first.items() if abs(p[1] - y_top) < 1e-6 and abs(p[0] - x_tip) < 0.02]
    tip = [i for _, i in sorted(row)[:2]]
    if not tip:
        sys.exit(f"no particle at y = {y_top} near x = {x_tip}")
    rows = []
    for t, path in series:
        now = read(path)
        if not all(i in now for i in tip):
            break
        ux = sum(now[i][0] - first[i][0] for i in tip) / len(tip)
        uy = sum(now[i][1] - first[i][1] for i in tip) / len(tip)
        rows.append((t, ux, uy))
    with open(dest, "w") as f:
        f.write(f"# {label}: the plate's tip displacement, the mean of particles {tip} of its top row\n")
        f.write(f"# (initially at {[first[i] for i in tip]}), from its particle CSVs every 0.01 s\n# t [s], ux [m], uy [m]\n")
        for t, ux, uy in rows:
            f.write(f"{t:.6f}\t{ux:.6e}\t{uy:.6e}\n")
    peak = max(rows, key=lambda r: r[1])
    print(f"{len(rows)} rows to t = {rows[-1][0]:.3f} s; ux peak {peak[1] * 1e3:.1f} mm at {peak[0]:.3f} s")


if __name__ == "__main__":
    main()

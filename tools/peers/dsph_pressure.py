"""The pressure at fixed points of a DualSPHysics run, from its particle
CSVs (`-sv:csv`), as its MeasureTool reads the example's "correct"
pressure points and as cosim reads a pressure probe with interpolate =
false: the Shepard average sum_j p_j V_j W / sum_j V_j W over the fluid
particles within the kernel's support (V_j = m / rho_j; the wall particles
left out). The pressure is the solver's Tait equation of its density,
p = c^2 rho0 / gamma ((rho / rho0)^gamma - 1). Written as a
whitespace-separated file (t, then a column per point) that a cosim probe
takes as a reference.

    python3 tools/peers/dsph_pressure.py RUNDIR C0 H OUT.tsv X,Y,Z [X,Y,Z ...]

RUNDIR: the solver's output (data/PartCsv_*.csv, RunPARTs.csv); C0: its
speed of sound (its .out file prints it); H: its smoothing length (the
cubic spline's support is 2 H). rho0 = 1000, gamma = 7 (the example's).
"""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(__file__))
from flexstruc_tip import parts  # noqa: E402

RHO0, GAMMA = 1000.0, 7.0


def cubic(r, h):
    """The 3-D cubic spline W(r, h) (Monaghan 1992)."""
    q = r / h
    a = 1.0 / (math.pi * h**3)
    if q < 1.0:
        return a * (1.0 - 1.5 * q * q + 0.75 * q**3)
    if q < 2.0:
        return a * 0.25 * (2.0 - q) ** 3
    return 0.0


def pressure_at(pts, point, h):
    """The Shepard-averaged pressure at `point` from (x, y, z, p, 1 / rho) fluid particles."""
    sw = swp = 0.0
    for x, y, z, p, inv_rho in pts:
        r = math.sqrt((x - point[0]) ** 2 + (y - point[1]) ** 2 + (z - point[2]) ** 2)
        if r < 2.0 * h:
            w = cubic(r, h) * inv_rho
            sw += w
            swp += w * p
    return swp / sw if sw > 0.0 else 0.0


def main():
    run, c0, h, out = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
    points = [tuple(float(v) for v in a.split(",")) for a in sys.argv[5:]]
    b = c0 * c0 * RHO0 / GAMMA
    rows = []
    for t, path in parts(run):
        pts = []
        with open(path) as f:
            next(f)
            for line in f:
                c = line.split(";")
                # Type 3 is fluid in DualSPHysics 5's CSV output.
                if len(c) > 8 and c[8].strip() == "3":
                    rho = float(c[7])
                    pts.append((float(c[0]), float(c[1]), float(c[2]), b * ((rho / RHO0) ** GAMMA - 1.0), 1.0 / rho))
        rows.append((t, [pressure_at(pts, q, h) for q in points]))
    with open(out, "w") as f:
        f.write("# DualSPHysics 5.4: pressure [Pa] at " + " ".join(f"({q[0]}, {q[1]}, {q[2]})" for q in points) + ", Shepard average over the fluid particles\n")
        for t, ps in rows:
            f.write(f"{t:.6f} " + " ".join(f"{p:.3f}" for p in ps) + "\n")
    print(f"{len(rows)} times, {len(points)} points -> {out}")


if __name__ == "__main__":
    main()

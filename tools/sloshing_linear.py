#!/usr/bin/env python3
"""Paper 5.1 by linear potential-flow theory: the sloshing tank's free
surface as a sum of its standing modes, each a forced undamped oscillator
started from rest, so the crests at the probe can be set against the
experiment's and ours without any SPH.

In the tank's frame (0 <= x <= L, depth h) a horizontal tank acceleration
a(t) adds the body force -a. The surface eta = sum_n eta_n(t) cos(k_n x),
k_n = n pi / L, n odd (the even modes are not forced), obeys
  eta_n'' + w_n^2 eta_n = -(w_n^2 / g) b_n a(t),
  w_n^2 = g k_n tanh(k_n h),   b_n = -4 L / (n pi)^2  (x's cosine series).
With the case's motion S = A (cos(w t) - 1), a = -A w^2 cos(w t) from t = 0,
and from rest: eta_n = F_n (cos(w t) - cos(w_n t)) / (w_n^2 - w^2).
No damping and no nonlinearity: the first crests, before either builds up,
are where it is worth reading.

Usage (from the repository root):
  python3 tools/sloshing_linear.py [PROBES.csv]   (ours, e.g. runs/validation/sloshing_tank/sloshing_tank_probes.csv)
"""
import sys

import numpy as np

from sloshing_crests import crests

L, H, A, T, G, X = 1.73, 0.6, 0.032, 1.3, 9.81, 0.05


def eta(t, modes=401):
    w = 2 * np.pi / T
    out = np.zeros_like(t)
    for n in range(1, modes + 1, 2):
        k = n * np.pi / L
        wn = np.sqrt(G * k * np.tanh(k * H))
        bn = -4 * L / (n * np.pi) ** 2
        f = -(wn**2 / G) * bn * (-A * w**2)
        out += f * (np.cos(w * t) - np.cos(wn * t)) / (wn**2 - w**2) * np.cos(k * X)
    return out


def main():
    ref = np.loadtxt("cases/reference/faltinsen2000_h0.6_T1.3_wave_elevation.tsv", comments="#")
    t = np.arange(0.0, 10.0, 0.001)
    lin = eta(t)
    curves = [("experiment", ref[:, 0], ref[:, 1]), ("linear theory", t, lin)]
    if len(sys.argv) > 1:
        d = np.loadtxt(sys.argv[1], delimiter=",", skiprows=1)
        curves.append(("ours", d[:, 0], d[:, 1]))
    w1 = np.sqrt(G * np.pi / L * np.tanh(np.pi / L * H))
    print(f"first mode period {2 * np.pi / w1:.4f} s, forcing period {T} s")
    for name, tt, yy in curves:
        cs = crests(tt, yy)
        print(f"{name:14s} crests (t s: eta m): " + ", ".join(f"{tt[k]:.2f}: {yy[k]:.4f}" for k in cs if tt[k] < 8.0))


if __name__ == "__main__":
    main()

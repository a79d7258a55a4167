#!/usr/bin/env python3
"""Runs shipped cases as shipped and prints the README's validation table.

Usage (from the repository root, after `cargo build --release --workspace`):
  python3 tools/validation.py [CASE ...]       (default: every case in cases/ but the benchmarks below)
  python3 tools/validation.py --table-only     (the table from the runs already made)
  python3 tools/validation.py --per-reference  (also RESULTS.md's table: one row per probe and reference)

Each case runs with `./target/release/cosim run cases/CASE.toml --out
runs/validation/CASE --quiet`, one after the other; the table comes from each
run's summary.json (the errors `cosim run` prints, the wall time and the
share of the machine's CPU time the hypervisor stole over the run: a wall
time is the machine's own only where that is small) and is written as
runs/validation/validation.csv and printed as Markdown.
"""
import csv
import json
import os
import subprocess
import sys

OUT = "runs/validation"
# Shipped cases too long for the table, run only when named: the paper's
# 1 s load ramp is 50 times the steps of cantilever_large_deflection.
BENCHMARKS = {"cantilever_large_deflection_paper"}


def run(case):
    out = os.path.join(OUT, case)
    cmd = ["./target/release/cosim", "run", f"cases/{case}.toml", "--out", out, "--quiet"]
    print(" ".join(cmd), file=sys.stderr, flush=True)
    subprocess.run(cmd, check=False, stdout=subprocess.DEVNULL)


def pct(v):
    return f"{100 * v:+.1f} %"


def measures(s):
    """The case's errors: per compared probe, peak and RMS against each
    reference; the band count; the analytical targets."""
    out = []
    for c in s["probes"]["comparisons"]:
        peak = (c["peak"] - c["peak_ref"]) / abs(c["peak_ref"])
        out.append(f"{c['probe']} peak {pct(peak)}, RMS {100 * c['rms'] / abs(c['peak_ref']):.1f} % of peak vs {c['reference']}")
    for b in s["probes"]["bands"]:
        out.append(f"{b['probe']} in the references' band at {b['inside']} of {b['of']} times")
    for e in s["probes"]["errors"]:
        m = e["measure"]
        for tag, what in ((" vs expected ", ""), (" period err vs ", " period"), (" amplitude err vs ", " amplitude")):
            if tag in m:
                probe, target = m.split(tag)
                out.append(f"{probe}{what} {100 * e['value']:.2f} % off the target {target}")
    return out


def table(cases):
    rows = []
    for case in cases:
        path = os.path.join(OUT, case, "summary.json")
        if not os.path.exists(path):
            continue
        s = json.load(open(path))
        parts = [f"{s[k]['particles']} {k}" for k in ("fluid", "solid") if s.get(k) and s[k]["particles"]]
        if s.get("fluid") and s["fluid"].get("walls"):
            parts.insert(1, f"{s['fluid']['walls']} wall")
        rows.append({
            "case": case,
            "exit": s["exit"],
            "particles": " + ".join(parts),
            "steps": " / ".join(f"{s[k]['substeps']} {k}" for k in ("fluid", "solid") if s.get(k) and s[k]["particles"]),
            "errors": "; ".join(measures(s)),
            "wall_s": f"{s['timing']['wall_seconds']:.1f}",
            "steal_percent": f"{100 * s['timing']['host']['steal']:.1f}" if s["timing"].get("host") else "",
            "command": f"cosim run cases/{case}.toml",
        })
    with open(os.path.join(OUT, "validation.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()) if rows else ["case"])
        w.writeheader()
        w.writerows(rows)
    print("| case | particles | steps | error against the references | wall [s] (steal) | exit |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| `{r['case']}` | {r['particles']} | {r['steps']} | {r['errors']} | {r['wall_s']} ({r['steal_percent']} %) | {r['exit']} |")


def per_reference(cases):
    """One row per probe and reference (peaks like with like: ours is the
    extremum in the reference's lobe, `sinks::compare`), and one per
    analytical target, with the case's wall time."""
    print("| case | probe | reference | ours | reference's | peak error | RMS / peak | wall [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for case in cases:
        path = os.path.join(OUT, case, "summary.json")
        if not os.path.exists(path):
            continue
        s = json.load(open(path))
        wall = f"{s['timing']['wall_seconds']:.0f}"
        for c in s["probes"]["comparisons"]:
            peak = (c["peak"] - c["peak_ref"]) / abs(c["peak_ref"])
            print(f"| `{case}` | {c['probe']} | {c['reference']} | {c['peak']:.5g} at {c['t_peak']:.3f} s | {c['peak_ref']:.5g} at {c['t_peak_ref']:.3f} s | {pct(peak)} | {100 * c['rms'] / abs(c['peak_ref']):.1f} % | {wall} |")
        for e in s["probes"]["errors"]:
            m = e["measure"]
            if " vs expected " in m:
                probe, target = m.split(" vs expected ")
                print(f"| `{case}` | {probe} | {target} (target) | | | {100 * e['value']:.2f} % off | | {wall} |")


def main():
    args = sys.argv[1:]
    table_only = "--table-only" in args
    cases = [a for a in args if not a.startswith("--")]
    if not cases:
        cases = sorted(f[:-5] for f in os.listdir("cases") if f.endswith(".toml") and f[:-5] not in BENCHMARKS)
    os.makedirs(OUT, exist_ok=True)
    if not table_only:
        for c in cases:
            run(c)
    table(cases)
    if "--per-reference" in args:
        print()
        per_reference(cases)


if __name__ == "__main__":
    main()

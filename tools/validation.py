#!/usr/bin/env python3
"""Runs shipped cases as shipped and prints the README's validation table.

Usage (from the repository root, after `cargo build --release --workspace`):
  python3 tools/validation.py [CASE ...]       (default: every case in cases/)
  python3 tools/validation.py --table-only     (the table from the runs already made)

Each case runs with `./target/release/cosim run cases/CASE.toml --out
runs/validation/CASE --quiet`, one after the other; the table comes from each
run's summary.json (the errors `cosim run` prints) and is written as
runs/validation/validation.csv and printed as Markdown.
"""
import csv
import json
import os
import subprocess
import sys

OUT = "runs/validation"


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
        if " vs expected " in e["measure"] or " period err " in e["measure"] or " amplitude err " in e["measure"]:
            out.append(f"{e['measure'].replace(' err', '')}: |err| {100 * e['value']:.2f} %")
    return out


def table(cases):
    rows = []
    for case in cases:
        path = os.path.join(OUT, case, "summary.json")
        if not os.path.exists(path):
            continue
        s = json.load(open(path))
        parts = [f"{s[k]['particles']} {k}" for k in ("fluid", "solid") if s.get(k)]
        rows.append({
            "case": case,
            "exit": s["exit"],
            "particles": " + ".join(parts),
            "errors": "; ".join(measures(s)),
            "wall_s": f"{s['timing']['wall_seconds']:.1f}",
            "steal_percent": f"{100 * s['timing']['host']['steal']:.1f}" if s["timing"].get("host") else "",
            "command": f"cosim run cases/{case}.toml",
        })
    with open(os.path.join(OUT, "validation.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()) if rows else ["case"])
        w.writeheader()
        w.writerows(rows)
    print("| case | particles | error against the references | wall [s] | exit |")
    print("|---|---|---|---|---|")
    for r in rows:
        print(f"| `{r['case']}` | {r['particles']} | {r['errors']} | {r['wall_s']} | {r['exit']} |")


def main():
    args = sys.argv[1:]
    table_only = "--table-only" in args
    cases = [a for a in args if not a.startswith("--")]
    if not cases:
        cases = sorted(f[:-5] for f in os.listdir("cases") if f.endswith(".toml"))
    os.makedirs(OUT, exist_ok=True)
    if not table_only:
        for c in cases:
            run(c)
    table(cases)


if __name__ == "__main__":
    main()

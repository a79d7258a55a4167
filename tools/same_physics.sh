#!/usr/bin/env bash
# Runs every shipped case for a short time with the binaries of two commits and
# checks that their probe CSVs' rows are identical, byte for byte: a
# refactoring must not change the physics. Each commit runs its own case
# files; the header rows (labels, not physics) are not compared.
#
#   tools/same_physics.sh BASE [END_TIME [CASE...]]
#
# BASE is any git revision; it is built once in its own worktree and target
# directory (kept under target/same-physics/ for the next call). The working
# tree is built as it is. END_TIME (default 0.05 s) caps each case's
# run.end_time; probes are sampled every END_TIME / 20. CASE names (file
# stems) restrict the comparison (and the runs) to those cases; the base's
# outputs are kept per end time and case. An END_TIME past a case's own runs
# it to its end: `tools/same_physics.sh bd70cb0 10 hydrostatic_elastic_plate
# elastic_gate elastic_gate_e1mpa dam_break_elastic_obstacle` compares the
# coupled cases over their whole length.
set -euo pipefail
cd "$(dirname "$0")/.."
base=${1:?usage: tools/same_physics.sh BASE [END_TIME]}
end=${2:-0.05}
only=("${@:3}")
root=$PWD
rev=$(git rev-parse --short "$base")
work="$root/target/same-physics"
mkdir -p "$work"

tree="$work/tree-$rev"
if [ ! -d "$tree" ]; then
    git worktree add --detach "$tree" "$rev" >/dev/null
fi
if [ ! -x "$work/target-$rev/release/cosim" ]; then
    echo "building $rev in $tree" >&2
    (cd "$tree" && CARGO_TARGET_DIR="$work/target-$rev" cargo build --release --workspace -q)
fi
echo "building the working tree" >&2
cargo build --release --workspace -q

selected() { # name
    [ ${#only[@]} -eq 0 ] && return 0
    local o
    for o in "${only[@]}"; do [ "$o" = "$1" ] && return 0; done
    return 1
}

run_all() { # bin_dir cases_dir out_dir [keep]
    local bin=$1 cases=$2 out=$3 keep=${4:-}
    [ -n "$keep" ] || rm -rf "$out"
    mkdir -p "$out"
    for c in "$cases"/*.toml; do
        local name case_end
        name=$(basename "$c" .toml)
        selected "$name" || continue
        # A kept output (the base's) is run once per end time.
        [ -n "$keep" ] && [ -f "$out/$name.done" ] && continue
        case_end=$(sed -n 's/^end_time *= *\([0-9.eE+-]*\).*/\1/p' "$c" | head -1)
        case_end=$(awk -v a="$case_end" -v b="$end" 'BEGIN { print (a < b) ? a : b }')
        local dt
        dt=$(awk -v e="$case_end" 'BEGIN { print e / 20 }')
        "$bin/cosim" run "$c" --quiet --out "$out/$name" --set run.end_time="$case_end" --set run.probe_interval="$dt" --set run.vtk=false --set run.log_every=0 >"$out/$name.txt" 2>&1 || {
            echo "$name: cosim exited $? ($out/$name.txt)" >&2
        }
        [ -z "$keep" ] || touch "$out/$name.done"
    done
}

# The base commit's outputs are kept, case by case, for the next call with the same end time.
base_out="$work/out-$rev-$end"
run_all "$work/target-$rev/release" "$tree/cases" "$base_out" keep
# The working tree's binaries copied, so that a build during the runs does not change them.
rm -rf "$work/bin-head"
mkdir -p "$work/bin-head"
cp "$root/target/release/cosim" "$root/target/release/fluid-server" "$root/target/release/solid-server" "$work/bin-head/"
run_all "$work/bin-head" "$root/cases" "$work/out-head"

fail=0
for c in cases/*.toml; do
    name=$(basename "$c" .toml)
    selected "$name" || continue
    a="$base_out/$name/${name}_probes.csv"
    b="$work/out-head/$name/${name}_probes.csv"
    if [ ! -s "$a" ] || [ ! -s "$b" ]; then
        echo "MISSING  $name"
        fail=1
    elif cmp -s <(tail -n +2 "$a") <(tail -n +2 "$b"); then
        echo "same     $name ($(($(wc -l <"$a") - 1)) rows)"
    else
        echo "DIFFER   $name"
        fail=1
    fi
done
exit $fail

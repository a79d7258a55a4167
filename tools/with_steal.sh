#!/usr/bin/env bash
# Runs a command and prints, after it, the machine's CPU shares over its run
# from /proc/stat: busy and stolen by the hypervisor (steal). On a virtual
# machine with steal, wall times overstate a run's cost; `cosim run` and
# `cosim sweep` report the same shares themselves.
#   tools/with_steal.sh ./target/release/examples/fluid_step 0.01 200
set -euo pipefail
read -r _ u0 n0 s0 i0 w0 q0 sq0 st0 _ < /proc/stat
"$@"
read -r _ u1 n1 s1 i1 w1 q1 sq1 st1 _ < /proc/stat
busy=$(( (u1 + n1 + s1 + q1 + sq1) - (u0 + n0 + s0 + q0 + sq0) ))
steal=$(( st1 - st0 ))
total=$(( busy + steal + (i1 + w1) - (i0 + w0) ))
if (( total > 0 )); then
  awk -v b="$busy" -v s="$steal" -v t="$total" 'BEGIN { printf "host: %.1f %% busy, %.1f %% stolen by the hypervisor (/proc/stat)\n", 100 * b / t, 100 * s / t }' >&2
fi

#!/usr/bin/env bash
# The cost of the gradient of every criterion to every parameter (analysis included) and of the
# stateful analysis, in fast analyses (omega and z, mode_count = 1), counted in instructions by
# valgrind on the bundled U-tube at 16, 256 and 1024 elements (examples/gradient_cost.rs), and the
# gradient with one mode listed (--modes 1, the fast analysis's options). Unlike
# wall times, which vary by 10-30 % between runs on a shared machine, the counts come out the same
# on every run. Needs valgrind. Takes about two minutes.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --example gradient_cost
bin=target/release/examples/gradient_cost
count() { # instructions of `gradient_cost FACTOR JOB REPS`
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$@" 2>&1 |
    sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
printf '%9s %16s %22s %28s %28s\n' elements "fast analysis" "stateful analysis" "all-criteria gradient" \
  "gradient, one mode listed"
for factor in 1 16 64; do
  reps=$((64 / factor))
  none=$(count "$factor" none 1)
  fast=$(( ($(count "$factor" fast "$reps") - none) / reps ))
  stateful=$(( ($(count "$factor" stateful "$reps") - none) / reps ))
  gradient=$(( $(count "$factor" gradient 1) - none ))
  one=$(( $(count "$factor" gradient1 1) - none ))
  printf '%9d %13.1fM %13.1fM (%5.2f) %19.1fM (%5.2f) %19.1fM (%5.2f)\n' $((16 * factor)) \
    "$(echo "$fast / 1000000" | bc -l)" "$(echo "$stateful / 1000000" | bc -l)" "$(echo "$stateful / $fast" | bc -l)" \
    "$(echo "$gradient / 1000000" | bc -l)" "$(echo "$gradient / $fast" | bc -l)" \
    "$(echo "$one / 1000000" | bc -l)" "$(echo "$one / $fast" | bc -l)"
done

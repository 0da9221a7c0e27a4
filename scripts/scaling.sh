#!/usr/bin/env bash
# How the commands with derivatives scale with the mesh: the bundled U-tube refined 8, 32, 64
# and 125 times (128 to 2000 elements), each run with GNU time for its wall time and peak
# memory: `analyze` (the fast analysis), `gradcheck` with three parameters (a node and the two
# diameters; see the README for segment parameters on fine meshes) and two criteria, and
# `analyze --gradients` (every criterion to every parameter).
# Prints a table and the exponents of time and memory between the smallest and largest mesh
# (the memory includes the program's fixed few MB, so its exponent understates the growth).
# Needs /usr/bin/time (GNU time). Takes a few minutes, most of it the 2000-element gradient.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin=target/release/coriolis
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
measure() { # prints "seconds kilobytes" of the command
  /usr/bin/time -f "%e %M" -o "$work/time" "$@" > /dev/null 2>&1 || { echo "failed: $*" >&2; exit 1; }
  cat "$work/time"
}
printf '%9s %24s %24s %24s\n' elements "analyze (s, MB)" "gradcheck 3 params" "analyze --gradients"
rows=()
for factor in 8 32 64 125; do
  tube="$work/u$factor.toml"
  arc=$((12 * factor)); leg=$((2 * factor))
  sed -e "s/^elements = 12$/elements = $arc/; s/^elements = 2$/elements = $leg/" \
      -e "s/nodes = \[2, 14\]/nodes = [$leg, $((leg + arc))]/" fixtures/sultan_hemp_utube.toml > "$tube"
  n=$((arc + 2 * leg))
  a=($(measure "$bin" analyze "$tube"))
  c=($(measure "$bin" gradcheck "$tube" --params "node.$((leg + arc / 2)).y,outer_diameter,inner_diameter" --criteria omega,z))
  g=($(measure "$bin" analyze "$tube" --gradients))
  printf '%9d %15s %8.1f %15s %8.1f %15s %8.1f\n' "$n" "${a[0]}" "$(echo "${a[1]} / 1024" | bc -l)" \
    "${c[0]}" "$(echo "${c[1]} / 1024" | bc -l)" "${g[0]}" "$(echo "${g[1]} / 1024" | bc -l)"
  rows+=("$n ${a[*]} ${c[*]} ${g[*]}")
done
first=(${rows[0]}); last=(${rows[-1]})
exponent() { echo "l($2 / $1) / l(${last[0]} / ${first[0]})" | bc -l; }
printf 'exponents from %d to %d elements: gradcheck time %.2f, memory %.2f; gradients time %.2f, memory %.2f\n' \
  "${first[0]}" "${last[0]}" "$(exponent "${first[3]}" "${last[3]}")" \
  "$(exponent "${first[4]}" "${last[4]}")" "$(exponent "${first[5]}" "${last[5]}")" "$(exponent "${first[6]}" "${last[6]}")"

#!/usr/bin/env bash
# Regenerate the paper's Figure 2 for the bundled U-tube: the outer diameter over 9 values from
# 1.0 to 1.1 times nominal (inner diameter fixed), and the apex node (node 8) moved along y over
# 9 values between 90 % and 110 % of its distance from the clamped ends (y = 0).
# Writes docs/figure2_outer_diameter.{svg,csv} and docs/figure2_apex_y.{svg,csv}.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p docs
cargo build --release --quiet
bin=target/release/coriolis
tube=fixtures/sultan_hemp_utube.toml
"$bin" sweep "$tube" --param outer_diameter --from 1.0 --to 1.1 --steps 9 \
  --svg docs/figure2_outer_diameter.svg --csv docs/figure2_outer_diameter.csv
"$bin" sweep "$tube" --param node.8.y --from 0.9 --to 1.1 --steps 9 \
  --svg docs/figure2_apex_y.svg --csv docs/figure2_apex_y.csv

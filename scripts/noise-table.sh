#!/usr/bin/env bash
# docs/results.md's paper-sine noise × start table (24 runs of 40 s, seconds).
# Usage: scripts/noise-table.sh [path/to/longwall]; scripts/tables.py scripts/noise-table.sh writes it into the page, stamped.
source "$(dirname "$0")/common.sh"
out=$scratch
echo "| σ (µm) | start | PI Ae / Me / Se | NNOC paper Ae / Me / Se | NNOC robust Ae / Me / Se | robust at limit |"
echo "|---|---|---|---|---|---|"
for sigma in 0 1 10 30; do
  for start in balanced unbalanced; do
    row="| $sigma | $start"
    for c in "--controller pi" "--tuning paper" "--tuning robust"; do
      $bin sim --preset paper-sine $c --noise "${sigma}e-6" --start $start --record-every 1000 --quiet --force --out "$out/r"
      row="$row | $(python3 -c "import json; t=json.load(open('$out/r/summary.json'))['tracking'][0]; print('%.4f / %.3f / %.4f' % (t['ae_mm'], t['me_mm'], t['se_mm']))")"
    done
    row="$row | $(python3 -c "import json; print('%.2f %%' % json.load(open('$out/r/summary.json'))['saturation_pct'][0])") |"
    echo "$row"
  done
done

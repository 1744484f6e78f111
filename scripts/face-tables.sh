#!/usr/bin/env bash
# docs/results.md's simulated Table 2 and the cooperation comparison (sections table2 and
# cooperation). Usage: scripts/face-tables.sh [path/to/longwall], or scripts/tables.py
# scripts/face-tables.sh to write them into the page, stamped (the face runs take about 10 s each)
source "$(dirname "$0")/common.sh"
out=$scratch
summary() { python3 - "$1" "$2" <<'PY'
import json, sys
s = json.load(open(sys.argv[1] + '/summary.json'))
mode = sys.argv[2]
if mode == 'table2':
    print(' | '.join('%.3f / %.3f / %.3f' % (t['ae_mm'], t['me_mm'], t['se_mm']) for t in s['tracking']))
else:
    ae = [t['ae_mm'] for t in s['tracking']]; f = s['face']
    print('%.4f | %.4f | %.3f | %.3f | %.0f | %.3f' % (sum(ae) / len(ae), max(ae), f['max_neighbour_gap_mm'], f['max_neighbour_gap_moving_mm'], f['max_coupling_force_n'], f['straightness_final_mm']))
PY
}
echo "<!-- section: table2 -->"
echo "Simulated Table 2 (paper-rig; Ae / Me / Se in mm per cylinder)"
echo
echo "| controller | cylinder 1 | cylinder 2 | cylinder 3 |"
echo "|---|---|---|---|"
echo "| paper, PI (rig) | 2.87 / 4.31 / 0.59 | 2.87 / 4.10 / 0.60 | 2.64 / 3.99 / 0.57 |"
echo "| paper, NNOC (rig) | 0.51 / 3.95 / 0.74 | 0.55 / 4.44 / 0.89 | 0.44 / 2.31 / 0.42 |"
for c in "pi:--controller pi" "NNOC paper:--tuning paper" "NNOC robust:--tuning robust"; do
  $bin sim --preset paper-rig ${c#*:} --quiet --force --out "$out/r"
  echo "| simulated, ${c%%:*} | $(summary "$out/r" table2) |"
done
echo "<!-- section: cooperation -->"
echo "Cooperation (mean and worst Ae in mm, largest neighbour-gap deviation overall and while both push in mm, largest coupling force in N, final straightness in mm)"
echo
echo "| preset | controller | cooperation | mean Ae | worst Ae | gap dev | gap dev moving | max f_c | straightness |"
echo "|---|---|---|---|---|---|---|---|---|"
for preset in paper-rig face; do
  for t in robust paper; do
    for coop in on off; do
      flag=""; [ "$coop" = off ] && flag="--no-cooperation"
      $bin sim --preset $preset --tuning $t $flag --quiet --force --out "$out/r"
      echo "| $preset | NNOC $t | $coop | $(summary "$out/r" coop) |"
    done
  done
  $bin sim --preset $preset --controller pi --quiet --force --out "$out/r"
  echo "| $preset | PI | — | $(summary "$out/r" coop) |"
done

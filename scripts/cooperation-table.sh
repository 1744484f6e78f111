#!/usr/bin/env bash
# Regenerates docs/results.md's cooperation table: the `longwall` preset on 40 supports, healthy and
# with each scenario file, under every cooperation mode (NNOC). Fifteen 800 s runs of about 35 s
# each, two at a time. Usage: scripts/cooperation-table.sh [path/to/longwall];
# scripts/tables.py scripts/cooperation-table.sh writes it into the page, stamped.
source "$(dirname "$0")/common.sh"
out=$scratch

"$bin" sim --preset longwall --supports 40 --duration 800 --record-every 250 --print-config \
  > "$out/healthy.toml"
cases=(healthy:"$out/healthy.toml" hard-spot:deploy/scenarios/hard-spot.toml
       weak-ram:deploy/scenarios/weak-ram.toml failed-support:deploy/scenarios/failed-support.toml
       stalled-ram:deploy/scenarios/stalled-ram.toml)
jobs=()
for c in "${cases[@]}"; do
  for mode in none paper governor; do
    jobs+=("${c%%:*} $mode ${c#*:}")
  done
done
printf '%s\n' "${jobs[@]}" | xargs -P 2 -L 1 sh -c \
  '"$0" sim "$3" --cooperation "$2" --quiet --out "'"$out"'/$1-$2" >/dev/null' "$bin"

echo "| face | cooperation | at a stop s | largest θ ° | largest f_c kN | pass s | straightness final mm | mean Ae / largest Me mm | wall s |"
echo "|---|---|---|---|---|---|---|---|---|"
for c in "${cases[@]}"; do
  for mode in none paper governor; do
    python3 - "$out/${c%%:*}-$mode" "${c%%:*}" "$mode" <<'PY'
import json, sys
s = json.load(open(sys.argv[1] + '/summary.json'))
f = s['face']; ae = [t['ae_mm'] for t in s['tracking']]; me = [t['me_mm'] for t in s['tracking']]
passed = 'never' if f['pass_time_s'] is None else '%.1f' % f['pass_time_s']
print('| %s | %s | %.1f | %.3f | %.1f | %s | %.2f | %.3f / %.1f | %.0f |' % (
    sys.argv[2], sys.argv[3], f['joint_stop_s'], f['max_joint_angle_deg'],
    f['max_coupling_force_n'] / 1e3, passed, f['straightness_final_mm'],
    sum(ae) / len(ae), max(me), s['runtime']['wall_s']))
PY
  done
done

#!/usr/bin/env bash
# docs/results.md's healthy figures of the full-scale face (`longwall`): NNOC and PI on 40
# supports, and NNOC on the full 150 with `--economy hold` (docs/performance.md, "Economies").
# The two 40-support runs side by side, then the full face: about 4 minutes on two cores.
# Usage: scripts/longwall-table.sh [path/to/longwall]; scripts/tables.py
# scripts/longwall-table.sh writes it into the page, stamped.
source "$(dirname "$0")/common.sh"
out=$scratch
"$bin" sim --preset longwall --supports 40 --quiet --out "$out/nnoc-40" >/dev/null &
nnoc=$!
"$bin" sim --preset longwall --supports 40 --controller pi --quiet --out "$out/pi-40" >/dev/null
wait "$nnoc"
"$bin" sim --preset longwall --economy hold --quiet --out "$out/nnoc-150" >/dev/null
python3 - "$out" <<'PY'
import json, os, sys
out = sys.argv[1]
print('| run | mean Ae mm | largest Me mm | straightness largest / final mm | largest θ ° | at a stop s | largest f_c kN | pass s | wall s |')
print('|---|---|---|---|---|---|---|---|---|')
for label, name in [('NNOC, 40 supports', 'nnoc-40'), ('PI, 40 supports', 'pi-40'),
                    ('NNOC, 150 supports, `--economy hold`', 'nnoc-150')]:
    s = json.load(open(os.path.join(out, name, 'summary.json')))
    f = s['face']; ae = [t['ae_mm'] for t in s['tracking']]; me = [t['me_mm'] for t in s['tracking']]
    passed = 'never' if f['pass_time_s'] is None else '%.1f' % f['pass_time_s']
    print('| %s (%.1f s) | %.3f | %.2f | %.2f / %.2f | %.3f | %.1f | %.1f | %s | %.0f |' % (
        label, s['ticks'] * s['dt_control_s'], sum(ae) / len(ae), max(me), f['straightness_max_mm'],
        f['straightness_final_mm'], f['max_joint_angle_deg'], f['joint_stop_s'],
        f['max_coupling_force_n'] / 1e3, passed, s['runtime']['wall_s']))
PY

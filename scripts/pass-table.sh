#!/usr/bin/env bash
# docs/performance.md's economy table: `longwall bench pass`, one pass of the `longwall` preset
# with `--economy hold,coarse` and then without any, in the same run, on 40 supports (about 2
# minutes) and on the full 150 (about 8 minutes): the wall time of each, their ratio, and what
# the economies change in the pass (pass time, final straightness, mean Ae, the largest
# difference of any support's position at a recorded tick).
# Usage: scripts/pass-table.sh [path/to/longwall]; scripts/tables.py scripts/pass-table.sh
# writes it into the page, stamped.
source "$(dirname "$0")/common.sh"
out=$scratch
"$bin" bench pass --supports 40 --out "$out/40" >&2
"$bin" bench pass --out "$out/150" >&2
python3 - "$out" <<'PY'
import json, os, sys
out = sys.argv[1]
print('| supports | economy | wall s | µs per support-tick | pass s | final straightness mm | mean Ae mm | largest connector force kN | on / off | largest position difference mm |')
print('|---|---|---|---|---|---|---|---|---|---|')
for n in ('40', '150'):
    r = json.load(open(os.path.join(out, n, 'bench.json')))['results']
    for c in r['cases']:
        passed = 'never' if c['pass_time_s'] is None else '%.1f' % c['pass_time_s']
        first = c['economy'] != 'off'
        print('| %s | %s | %.1f | %.3f | %s | %.3f | %.4f | %.1f | %s | %s |' % (
            n, c['economy'], c['wall_s'], c['support_tick_us'], passed,
            c['straightness_final_mm'], c['mean_ae_mm'], c['max_connector_force_kn'],
            '%.3f (%.1f×)' % (r['wall_ratio'], 1 / r['wall_ratio']) if first else '',
            '%.3f' % r['max_position_difference_mm'] if first else ''))
PY

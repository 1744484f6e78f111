#!/usr/bin/env bash
# docs/results.md's Section 4.1 tables (`paper-sine`, 40 s at 1 kHz, balanced start, no noise):
# PI and NNOC (tunings paper and robust) next to the paper's figures (Wang et al., Mathematics
# 2024, 12(12), 1866, Section 4.1: its Ae/Me/Se and observer errors, as in
# crates/scenario/src/presets/published.rs), then the observer's errors (section observer).
# Three runs, seconds. Usage: scripts/paper-table.sh [path/to/longwall];
# scripts/tables.py scripts/paper-table.sh writes them into the page, stamped.
source "$(dirname "$0")/common.sh"
out=$scratch
"$bin" sim --preset paper-sine --controller pi --quiet --out "$out/pi" >/dev/null
"$bin" sim --preset paper-sine --tuning paper --quiet --out "$out/paper" >/dev/null
"$bin" sim --preset paper-sine --tuning robust --quiet --out "$out/robust" >/dev/null
python3 - "$out" <<'PY'
import json, os, sys
out = sys.argv[1]
runs = [('PI (800, 20)', 'pi', ('0.89', '1.76', '0.54')),
        ('NNOC `paper`', 'paper', ('0.10', '0.46', '0.09')),
        ('NNOC `robust`', 'robust', ('—', '—', '—'))]
print('<!-- section: errors -->')
print('| controller | Ae | Me | Se | paper Ae | paper Me | paper Se |')
print('|---|---|---|---|---|---|---|')
summaries = {}
for label, name, paper in runs:
    s = summaries[name] = json.load(open(os.path.join(out, name, 'summary.json')))
    t = s['tracking'][0]
    print('| %s | %.4g | %.4g | %.4g | %s | %s | %s |' % (label, t['ae_mm'], t['me_mm'], t['se_mm'], *paper))
print('<!-- section: observer -->')
print('| tuning | velocity mm/s | acceleration m/s² | \\|Φ − Φ̂\\| / \\|Φ\\| |')
print('|---|---|---|---|')
for label, name in [('paper', 'paper'), ('robust', 'robust')]:
    e = summaries[name]['estimation'][0]
    print('| `%s` | %.2f | %.2f | %.1f %% |' % (label, e['velocity_mae_mm_s'], e['accel_mae_m_s2'], e['phi_rel_pct']))
print('| the paper | 8.84 | 2.35 | 3.13 % |')
PY

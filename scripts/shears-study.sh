#!/usr/bin/env bash
# The study of many shears (docs/shears.md, "The study"): the soft floor of
# deploy/scenarios/soft-floor.toml on 40 supports over 10 passes, under each alignment mode
# (none, offsets, neighbours), for the paper's proposal (the `longwall` preset: NNOC on
# proportional valves, the governor) and for today's practice (`longwall-installed`: on/off
# valves, a target stroke with neighbour interlocks, the installed sensor). Runs the two sweeps
# deploy/sweeps/shears-study.toml and shears-study-installed.toml side by side (six points of
# 10 to 14 minutes each: 30 to 40 minutes on two cores), writes OUT/study.md (the table
# docs/shears.md holds: the pan line's range after passes 1, 5 and 10, the shield line's and
# the largest connector force after the last, the stalls declared and the pass of the first,
# the bound `offsets` states) and one report per practice comparing its three modes pass by
# pass (OUT/<practice>/passes-report.html).
# Usage: scripts/shears-study.sh [path/to/longwall] [OUT]   (OUT: runs/shears-study)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/release/longwall}
out=${2:-runs/shears-study}
[[ -x $bin ]] || { echo "build first: cargo build --release (or pass the binary)" >&2; exit 1; }
mkdir -p "$out"
# The two sweeps side by side, a core each (a sweep resumes the points it finished).
"$bin" sweep deploy/sweeps/shears-study.toml --out "$out/proposal" --jobs 1 --quiet &
proposal=$!
"$bin" sweep deploy/sweeps/shears-study-installed.toml --out "$out/practice" --jobs 1 --quiet
wait "$proposal"

python3 - "$bin" "$out" <<'PY'
import csv, json, os, subprocess, sys

bin, out = sys.argv[1], sys.argv[2]
rows = ['| practice | alignment | pan range after pass 1 / 5 / 10 (mm) | worst (mm) | trend (mm/pass) | shield range after 10 (mm) | largest connector force (kN) | stalls (first in pass) | offsets\' bound (mm) | complete |',
        '|---|---|---|---|---|---|---|---|---|---|']
for practice, label in [('practice', "today's practice"), ('proposal', "the paper's proposal")]:
    sweep = os.path.join(out, practice)
    points = list(csv.DictReader(open(os.path.join(sweep, 'sweep.csv'))))
    dirs = []
    for p in points:
        d = os.path.join(sweep, p['dir'])
        dirs.append(d)
        s = json.load(open(os.path.join(d, 'summary.json')))
        rec = s['passes']['records']
        at = lambda k: '%.1f' % rec[min(k, len(rec)) - 1]['pan']['range_mm']
        stalls = s['faults']['stalled']
        if stalls:
            first = min(x['t_s'] for x in stalls)
            in_pass = next((r['pass'] + 1 for r in rec if r['t_s'] >= first), len(rec))
            stalled = '%d (%d)' % (len(stalls), in_pass)
        else:
            stalled = '0'
        bound = s['passes'].get('offsets_bound_mm')
        rows.append('| %s | %s | %s / %s / %s | %.1f | %+.2f | %.1f | %.0f | %s | %s | %s |' % (
            label, p['alignment.mode'], at(1), at(5), at(10),
            s['passes']['pan_range_worst_mm'],
            s['passes']['pan_range_trend_mm_per_pass'],
            s['passes']['shield_range_final_mm'],
            s['passes']['max_connector_force_n'] / 1e3,
            stalled, '%.1f' % bound if bound is not None else '',
            s['complete']))
    subprocess.run([bin, 'report', *dirs], check=True, stdout=subprocess.DEVNULL)
    os.replace(os.path.join(dirs[0], 'report.html'), os.path.join(sweep, 'passes-report.html'))
    for svg in ('passes-straightness.svg', 'passes-face-line.svg'):
        src = os.path.join(dirs[0], svg)
        if os.path.exists(src):
            os.replace(src, os.path.join(sweep, svg))
text = '\n'.join(rows) + '\n'
open(os.path.join(out, 'study.md'), 'w').write(text)
print(text)
PY

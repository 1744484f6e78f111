#!/usr/bin/env bash
# The study of the face as installed (docs/study.md): on the same 40-support `longwall` face
# and the same faults, today's practice (target stroke, on/off valves, the installed sensor)
# against the paper's proposal on proportional valves (PI, NNOC without cooperation, NNOC
# with the governor), each with the fine sensor and with the installed one. Writes
# OUT/study.md (the table docs/study.md holds) and one run directory per cell: the scenario
# files cut to 24 supports (their faults sit at supports 18-22), 632 s simulated (the files'
# 800 s less the 16 supports' 10.5 s each), 35 runs two at a time: about 20 minutes on two
# cores.
# Usage: scripts/installed-study.sh [path/to/longwall] [OUT]   (OUT: runs/installed-study)
# Set STUDY_ROWS or STUDY_FACES (comma-separated names) to run a part of it; STUDY_PART=sweep
# runs only the second table: the healthy face under each assumption no source gives, at both
# ends of its range (OUT/sweep.md).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/release/longwall}
out=${2:-runs/installed-study}
[[ -x $bin ]] || { echo "build first: cargo build --release (or pass the binary)" >&2; exit 1; }
mkdir -p "$out"
"$bin" preset longwall-installed > "$out/installed.toml"

python3 - "$bin" "$out" <<'PY'
import concurrent.futures, json, os, subprocess, sys, tomllib

bin, out = sys.argv[1], sys.argv[2]
installed = tomllib.load(open(out + '/installed.toml', 'rb'))

def emit(d, prefix=''):
    """TOML text of a config dict (scalars, lists of scalars, tables, arrays of tables)."""
    def value(v):
        if isinstance(v, bool):
            return 'true' if v else 'false'
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, float):
            return repr(v) if v == v and abs(v) != float('inf') else ('nan' if v != v else ('inf' if v > 0 else '-inf'))
        if isinstance(v, list):
            return '[' + ', '.join(value(x) for x in v) + ']'
        return str(v)
    lines, tables, arrays = [], [], []
    for k, v in d.items():
        if isinstance(v, dict):
            tables.append((k, v))
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            arrays.append((k, v))
        else:
            lines.append('%s = %s' % (k, value(v)))
    text = '\n'.join(lines) + ('\n' if lines else '')
    for k, v in tables:
        name = prefix + k
        text += '\n[%s]\n' % name + emit(v, name + '.')
    for k, items in arrays:
        for item in items:
            name = prefix + k
            text += '\n[[%s]]\n' % name + emit(item, name + '.')
    return text

def scenario(name):
    return tomllib.load(open('deploy/scenarios/%s.toml' % name, 'rb'))

healthy = scenario('hard-spot')
healthy['resistance'].pop('hard_spots')
faces = {
    'healthy': healthy,
    'hard spot': scenario('hard-spot'),
    'weak ram': scenario('weak-ram'),
    'lost sensor': scenario('failed-support'),
    'stalled ram': scenario('stalled-ram'),
}

def fresh(table):
    """A copy of one of the installed preset's tables (a run may change its own)."""
    return json.loads(json.dumps(table))

def practice(c):
    c['valve'] = fresh(installed['valve'])
    c['sensor'] = fresh(installed['sensor'])
    c['controller']['kind'] = 'target-stroke'
    c['controller']['target_stroke'] = fresh(installed['controller']['target_stroke'])
    c['cooperation']['mode'] = 'none'

def proposal(kind, mode, sensor):
    def make(c):
        c['controller']['kind'] = kind
        c['cooperation']['mode'] = mode
        if kind == 'pi':
            # The governor's lead band for PI's normal lag (`longwall sim --controller pi`).
            c['cooperation']['governor']['lead_slow_m'] = 0.005
            c['cooperation']['governor']['lead_hold_m'] = 0.015
        if sensor == 'installed':
            c['sensor'] = fresh(installed['sensor'])
    return make

rows = {
    'today: target stroke, on/off valves, installed sensor': practice,
    'PI, fine sensor': proposal('pi', 'none', 'fine'),
    'PI, installed sensor': proposal('pi', 'none', 'installed'),
    'NNOC without cooperation, fine sensor': proposal('nnoc', 'none', 'fine'),
    'NNOC without cooperation, installed sensor': proposal('nnoc', 'none', 'installed'),
    'NNOC with the governor, fine sensor': proposal('nnoc', 'governor', 'fine'),
    'NNOC with the governor, installed sensor': proposal('nnoc', 'governor', 'installed'),
}
pick = lambda env, names: [n for n in names if not os.environ.get(env) or any(p.strip() and p.strip() in n for p in os.environ[env].split(','))]
row_names, face_names = pick('STUDY_ROWS', list(rows)), pick('STUDY_FACES', list(faces))

def slug(s):
    return ''.join(ch if ch.isalnum() else '-' for ch in s.lower()).strip('-')

SUPPORTS = 24

def run(row, face):
    c = json.loads(json.dumps(faces[face]))
    rows[row](c)
    c['face']['supports'] = SUPPORTS
    c['timing']['duration_s'] = 800.0 - (40 - SUPPORTS) * 10.5
    # One tolerance for every row: Cat PMC-R's window, a shield within 2 % of the 960 mm
    # stroke of its target has advanced.
    c['record']['pass_tolerance_m'] = 0.0192
    d = '%s/%s--%s' % (out, slug(row), slug(face))
    os.makedirs(d, exist_ok=True)
    path = d + '.toml'
    open(path, 'w').write(emit(c))
    subprocess.run([bin, 'sim', path, '--quiet', '--force', '--out', d], check=True)
    return json.load(open(d + '/summary.json'))

def cell(s):
    f = s['face']
    p = f.get('pass_time_s')
    return '%.1f mm, %.0f kN, %.0f s, %.0f s, %s, %d' % (
        f['straightness_final_mm'], f['max_connector_force_n'] / 1e3, f['joint_stop_s'],
        f.get('time_above_rated_s') or 0.0, '%.0f s' % p if p is not None else 'no pass',
        f.get('short_of_target_count', f.get('stall_count', 0)))

def setting(path, value):
    """A change of one dotted key of the config."""
    def change(c):
        *tables, key = path.split('.')
        for t in tables:
            c = c[t]
        c[key] = value
    return change

# The assumptions of the installed face (docs/practice.md, "Numbers no source gives"), each at
# the ends of its range, on the healthy face: today's practice and NNOC with the governor.
variations = [
    ('as in the preset', []),
    ('valve delays 50 / 60 ms', [setting('valve.opening_delay_s', 0.05), setting('valve.closing_delay_s', 0.06)]),
    ('valve delays 150 / 200 ms', [setting('valve.opening_delay_s', 0.15), setting('valve.closing_delay_s', 0.2)]),
    ('rated flow 100 L/min', [setting('valve.rated_flow_m3_s', 100 / 60000), setting('valve.max_flow_m3_s', 100 / 60000)]),
    ('rated flow 300 L/min', [setting('valve.rated_flow_m3_s', 300 / 60000), setting('valve.max_flow_m3_s', 300 / 60000)]),
    ('interlock 12 mm', [setting('controller.target_stroke.interlock_m', 0.012), setting('controller.target_stroke.interlock_hysteresis_m', 0.004)]),
    ('interlock 100 mm', [setting('controller.target_stroke.interlock_m', 0.1), setting('controller.target_stroke.interlock_hysteresis_m', 0.03)]),
    ('free angle 3° (a lighter conveyor)', [setting('conveyor.joint_limit_deg', 3.0)]),
    ('sensor 5 mm steps, σ 1 mm', [setting('sensor.quantum_m', 0.005), setting('sensor.noise_sigma_m', 0.001)]),
    ('sensor read every 200 ms, 100 ms late', [setting('sensor.period_s', 0.2), setting('sensor.latency_s', 0.1)]),
]
sweep_rows = {
    'today': practice,
    'NNOC with the governor': proposal('nnoc', 'governor', 'installed'),
}

def run_variation(row, name, changes):
    c = json.loads(json.dumps(faces['healthy']))
    sweep_rows[row](c)
    if row != 'today' and name.startswith(('valve', 'rated', 'interlock')):
        return None  # the proposal has no on/off valve and no interlock
    for change in changes:
        change(c)
    c['face']['supports'] = SUPPORTS
    c['timing']['duration_s'] = 800.0 - (40 - SUPPORTS) * 10.5
    c['record']['pass_tolerance_m'] = 0.0192
    d = '%s/sweep--%s--%s' % (out, slug(row), slug(name))
    os.makedirs(d, exist_ok=True)
    open(d + '.toml', 'w').write(emit(c))
    subprocess.run([bin, 'sim', d + '.toml', '--quiet', '--force', '--out', d], check=True)
    return json.load(open(d + '/summary.json'))

if os.environ.get('STUDY_PART') == 'sweep':
    with concurrent.futures.ThreadPoolExecutor(max_workers=int(os.environ.get('STUDY_JOBS', '2'))) as pool:
        futures = {(r, n): pool.submit(run_variation, r, n, ch) for n, ch in variations for r in sweep_rows}
        done = {k: f.result() for k, f in futures.items()}
    lines = ['The healthy face (%d supports) under each assumption at an end of its range; each cell as above.' % SUPPORTS, '',
             '| assumption | ' + ' | '.join(sweep_rows) + ' |', '|---|' + '---|' * len(sweep_rows)]
    for n, _ in variations:
        lines.append('| %s | ' % n + ' | '.join(cell(done[(r, n)]) if done[(r, n)] else '—' for r in sweep_rows) + ' |')
    text = '\n'.join(lines) + '\n'
    open(out + '/sweep.md', 'w').write(text)
    print(text)
    sys.exit(0)

jobs = {}
with concurrent.futures.ThreadPoolExecutor(max_workers=int(os.environ.get('STUDY_JOBS', '2'))) as pool:
    for row in row_names:
        for face in face_names:
            jobs[(row, face)] = pool.submit(run, row, face)
    results = {k: f.result() for k, f in jobs.items()}

lines = ['Each cell: final straightness, largest connector force, time at a stop, time above the rated '
         'connector load, pass time, stalls (%d supports, %.0f s; pass and stalls within 19.2 mm).' % (SUPPORTS, 800.0 - (40 - SUPPORTS) * 10.5), '',
         '| row | ' + ' | '.join(face_names) + ' |', '|---|' + '---|' * len(face_names)]
for row in row_names:
    lines.append('| %s | ' % row + ' | '.join(cell(results[(row, f)]) for f in face_names) + ' |')
degraded = [(r, f, [d['support'] for d in results[(r, f)]['faults']['degraded']])
            for r in row_names for f in face_names if results[(r, f)]['faults']['degraded']]
lines += ['', 'Degraded supports (sensor watch): ' +
          ('; '.join('%s / %s: %s' % (r, f, sorted(set(d))) for r, f, d in degraded) or 'none')]
text = '\n'.join(lines) + '\n'
open(out + '/study.md', 'w').write(text)
print(text)
PY

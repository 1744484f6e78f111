#!/usr/bin/env bash
# The healthy `longwall` face (40 supports, the governor, proportional valves) on stroke sensors
# finer and coarser than the installed one (docs/control.md, "The sensor as installed"): for
# NNOC and PI on each sensor, the pass time, the final straightness, the mean and worst Ae, the
# time at a stop and the supports the sensor watch degraded. 22 runs two at a time, about 12
# minutes on two cores. Usage: scripts/sensor-table.sh [path/to/longwall] [OUT]
# (OUT: runs/sensor-table; the table goes to stdout and OUT/sensors.md).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/release/longwall}
out=${2:-runs/sensor-table}
[[ -x $bin ]] || { echo "build first: cargo build --release (or pass the binary)" >&2; exit 1; }
mkdir -p "$out"
"$bin" preset longwall > "$out/longwall.toml"

python3 - "$bin" "$out" <<'PY'
import concurrent.futures, json, os, subprocess, sys

bin, out = sys.argv[1], sys.argv[2]
base = open(out + '/longwall.toml').read()
fine = '[sensor]\nnoise_sigma_m = 0.00002\nquantum_m = 0.00001\n'
assert fine in base, 'the longwall preset no longer has the fine sensor this script replaces'

# (name, step m, noise σ m, period s, latency s): the installed sensor of `longwall-installed`,
# then each of its numbers finer or coarser, then all of them coarser at once.
sensors = [
    ('fine (the preset)', 1e-5, 2e-5, 0.001, 0.0),
    ('installed', 1e-3, 3e-4, 0.05, 0.02),
    ('finer: 0.5 mm, σ 0.1, 20 ms, 10 ms', 5e-4, 1e-4, 0.02, 0.01),
    ('coarser step: 2 mm', 2e-3, 3e-4, 0.05, 0.02),
    ('noisier: σ 1 mm', 1e-3, 1e-3, 0.05, 0.02),
    ('slower: 100 ms, 50 ms late', 1e-3, 3e-4, 0.1, 0.05),
    ('slower: 200 ms, 50 ms late', 1e-3, 3e-4, 0.2, 0.05),
    ('coarser: 2 mm, σ 0.5, 100 ms, 40 ms', 2e-3, 5e-4, 0.1, 0.04),
    ('coarser: 5 mm, σ 1, 100 ms, 50 ms', 5e-3, 1e-3, 0.1, 0.05),
    ('lagging: 1 mm, 50 ms, 80 ms late', 1e-3, 3e-4, 0.05, 0.08),
    ('fast and coarse: 2 mm, σ 0.5, 10 ms', 2e-3, 5e-4, 0.01, 0.0),
]

def run(job):
    i, (name, step, sigma, period, latency), controller = job
    text = base.replace(fine, '[sensor]\nnoise_sigma_m = %r\nquantum_m = %r\nperiod_s = %r\nlatency_s = %r\n'
                        % (sigma, step, period, latency))
    d = '%s/%02d-%s' % (out, i, controller)
    os.makedirs(d, exist_ok=True)
    open(d + '/in.toml', 'w').write(text)
    subprocess.run([bin, 'sim', d + '/in.toml', '--supports', '40', '--controller', controller,
                    '--out', d + '/run', '--force', '--quiet'], check=True)
    s = json.load(open(d + '/run/summary.json'))
    f, tr = s['face'], s['tracking']
    ae = [t['ae_mm'] for t in tr]
    passed = 'no pass' if f['pass_time_s'] is None else '%.0f s' % f['pass_time_s']
    degraded = s['faults']['degraded']
    return (i, controller, '%s, %.1f mm, %.2f / %.2f mm, %.0f s, %s' % (
        passed, f['straightness_final_mm'], sum(ae) / len(ae), max(ae), f['joint_stop_s'],
        ('degraded ' + ','.join(str(x) for x in degraded)) if degraded else 'none degraded'))

jobs = [(i, s, c) for i, s in enumerate(sensors) for c in ('nnoc', 'pi')]
with concurrent.futures.ThreadPoolExecutor(2) as pool:
    cells = {(i, c): text for i, c, text in pool.map(run, jobs)}
lines = ['| sensor | NNOC, governor | PI, governor |', '|---|---|---|']
for i, s in enumerate(sensors):
    lines.append('| %s | %s | %s |' % (s[0], cells[(i, 'nnoc')], cells[(i, 'pi')]))
table = '\n'.join(lines) + '\n\nEach cell: pass time, final straightness, mean / worst Ae, time at a stop, degraded supports.\n'
open(out + '/sensors.md', 'w').write(table)
print(table, end='')
PY

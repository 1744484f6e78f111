#!/usr/bin/env bash
# docs/results.md's `paper-rig-hw` tables (sections calibration, one-at-a-time, flat-error): PI and NNOC (tunings paper and robust) per
# cylinder on the preset (led by the valve's dead band) and on a friction-led calibration, next
# to Table 2; then each non-ideality switched on alone. Thirty 9 s runs, a few seconds in all.
# Usage: scripts/rig-hw-table.sh [path/to/longwall]; scripts/tables.py scripts/rig-hw-table.sh
# writes them into the page, stamped.
source "$(dirname "$0")/common.sh"
out=$scratch
"$bin" preset paper-rig-hw > "$out/hw.toml"

python3 - "$bin" "$out" <<'PY'
import json, re, subprocess, sys
bin, out = sys.argv[1], sys.argv[2]
hw = open(out + '/hw.toml').read()

def setting(text, key, value):
    """The config text with one key (unique in the file) set to a value."""
    text, n = re.subn(r'(?m)^%s = .*$' % key, '%s = %s' % (key, value), text)
    assert n == 1, key
    return text

def without(text, section):
    """The config text without one [section]."""
    return re.sub(r'(?ms)^\[%s\]\n.*?(?=^\[)' % re.escape(section), '', text)

def run(name, text, controller, tuning=None):
    path = '%s/%s.toml' % (out, name)
    open(path, 'w').write(text)
    d = '%s/%s-%s-%s' % (out, name, controller, tuning)
    args = [bin, 'sim', path, '--controller', controller, '--quiet', '--out', d]
    if tuning:
        args += ['--tuning', tuning]
    subprocess.run(args, check=True)
    return json.load(open(d + '/summary.json'))['tracking']

friction = hw
wide_band = setting(hw, 'dead_band_v', '2.4')
for key, value in [('dead_band_v', '0.5'), ('coulomb_n', '800.0'), ('breakaway_n', '1040.0'),
                   ('bristle_damping_n_s_per_m', '19300.0')]:
    friction = setting(friction, key, value)
controllers = [('PI', 'pi', None), ('NNOC paper', 'nnoc', 'paper'), ('NNOC robust', 'nnoc', 'robust')]

print('<!-- section: calibration -->')
print('| calibration | controller | cylinder 1 | cylinder 2 | cylinder 3 | worst off Table 2 PI |')
print('|---|---|---|---|---|---|')
print('| Table 2 (rig) | PI | 2.87 / 4.31 / 0.59 | 2.87 / 4.10 / 0.60 | 2.64 / 3.99 / 0.57 | |')
print('| Table 2 (rig) | NNOC | 0.51 / 3.95 / 0.74 | 0.55 / 4.44 / 0.89 | 0.44 / 2.31 / 0.42 | |')
table2 = [[2.87, 4.31, 0.59], [2.87, 4.10, 0.60], [2.64, 3.99, 0.57]]
for label, text in [('dead band 1.5 V, seals 150 N (`paper-rig-hw`)', hw),
                    ('dead band 2.4 V, seals 150 N', wide_band),
                    ('dead band 0.5 V, seals 800 N', friction)]:
    for name, kind, tuning in controllers:
        t = run(re.sub(r'\W+', '-', label)[:20], text, kind, tuning)
        cells = ['%.2f / %.2f / %.2f' % (c['ae_mm'], c['me_mm'], c['se_mm']) for c in t]
        worst = ''
        if kind == 'pi':
            worst = '%.0f %%' % max(abs(x / p - 1) * 100 for c, row in zip(t, table2)
                                    for x, p in zip((c['ae_mm'], c['me_mm'], c['se_mm']), row))
        print('| %s | %s | %s | %s |' % (label, name, ' | '.join(cells), worst))

plain = without(without(hw, 'valve'), 'resistance')
valve_only = without(hw, 'resistance')
cases = [('none (`paper-rig`)', plain),
         ('spool alone (40 Hz, ζ 0.7)', setting(valve_only, 'dead_band_v', '0.0')),
         ('dead band alone (1.5 V)', setting(valve_only, 'spool', '"ideal"')),
         ('seal friction alone (150 / 200 N)', without(hw, 'valve')),
         ('all (`paper-rig-hw`)', hw)]
print('<!-- section: one-at-a-time -->')
print('| switched on | PI mean Ae mm | NNOC paper mean Ae mm | NNOC robust mean Ae mm | PI / NNOC robust |')
print('|---|---|---|---|---|')
for i, (label, text) in enumerate(cases):
    ae = []
    for name, kind, tuning in controllers:
        t = run('alone%d' % i, text, kind, tuning)
        ae.append(sum(c['ae_mm'] for c in t) / len(t))
    print('| %s | %.3f | %.3f | %.3f | %.1f× |' % (label, ae[0], ae[1], ae[2], ae[0] / ae[2]))

# The floor on Se/Ae that Table 2's 0.21 runs into: an error that follows the push's reference
# (100 mm in 4 s along the septic smootherstep) until it reaches c and then stays at c, scored
# over the push plus 1 s as every index here is.
print('<!-- section: flat-error -->')
print('| flat error c mm | Ae mm | Se mm | Se/Ae |')
print('|---|---|---|---|')
for c in (2.2, 2.87, 3.2):
    e = []
    for k in range(5000):
        x = min(k / 4000.0, 1.0)
        yd = 100.0 * x**4 * (35 - 84 * x + 70 * x**2 - 20 * x**3)
        e.append(min(yd, c))
    ae = sum(e) / len(e)
    se = (sum((v - ae) ** 2 for v in e) / len(e)) ** 0.5
    print('| %.2f | %.2f | %.2f | %.2f |' % (c, ae, se, se / ae))
PY

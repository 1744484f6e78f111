#!/usr/bin/env bash
# docs/results.md's `paper-rig-hw` constant-speed tables (sections trapezoid, flat-error): PI per cylinder with the push
# made trapezoidal (schedule.profile = "trapezoid") at several accelerations, next to Table 2
# and to the smooth push; NNOC at one acceleration; then the Se/Ae floor of a flat error on
# each profile. Twelve 9 s runs, a few seconds in all.
# Usage: scripts/rig-hw-trapezoid.sh [path/to/longwall]; scripts/tables.py
# scripts/rig-hw-trapezoid.sh writes them into the page, stamped.
source "$(dirname "$0")/common.sh"
out=$scratch
"$bin" preset paper-rig-hw > "$out/hw.toml"

python3 - "$bin" "$out" <<'PY'
import csv, json, re, subprocess, sys
bin, out = sys.argv[1], sys.argv[2]
hw = open(out + '/hw.toml').read()
table2 = [[2.87, 4.31, 0.59], [2.87, 4.10, 0.60], [2.64, 3.99, 0.57]]
stroke_m, duration_s = 0.1, 4.0  # the preset's push (checked below)
assert 'stroke_m = 0.1\n' in hw and 'push_duration_s = 4.0\n' in hw

def trapezoid(text, accel):
    """The config text with its push made trapezoidal at `accel` m/s²."""
    text, n = re.subn(r'(?m)^push_duration_s = (.*)$',
                      r'push_duration_s = \1\nprofile = "trapezoid"\naccel_mps2 = %r' % accel, text)
    assert n == 1
    return text

def setting(text, key, value):
    text, n = re.subn(r'(?m)^%s = .*$' % key, '%s = %s' % (key, value), text)
    assert n == 1, key
    return text

def run(name, text, controller, tuning=None):
    """Per support: (Ae, Me, Se) in mm, and the share of its push with y behind y_d."""
    path = '%s/%s.toml' % (out, name)
    open(path, 'w').write(text)
    d = '%s/%s-%s-%s' % (out, name, controller, tuning)
    args = [bin, 'sim', path, '--controller', controller, '--quiet', '--out', d]
    if tuning:
        args += ['--tuning', tuning]
    subprocess.run(args, check=True)
    tracking = json.load(open(d + '/summary.json'))['tracking']
    pushing, behind = [0] * 3, [0] * 3
    with open(d + '/trace.csv') as f:
        for r in csv.DictReader(f):
            if r['active'] == '1':
                j = int(r['support'])
                pushing[j] += 1
                behind[j] += float(r['y_m']) < float(r['yd_m'])
    return [((c['ae_mm'], c['me_mm'], c['se_mm']), b / max(p, 1))
            for c, b, p in zip(tracking, behind, pushing)]

def ramp(accel):
    """Ramp time and cruise speed of the trapezoid (control::trajectory::trapezoid_ramp_s)."""
    d = max(duration_s**2 - 4 * stroke_m / accel, 0.0)
    t_r = min(2 * stroke_m / (accel * (duration_s + d**0.5)), duration_s / 2)
    return t_r, stroke_m / (duration_s - t_r)

def row(label, result, pi):
    cells = ['%.2f / %.2f / %.2f' % idx for idx, _ in result]
    worst = behind = ''
    if pi:
        worst = '%.0f %%' % max(abs(x / p - 1) * 100 for (idx, _), ref in zip(result, table2)
                                for x, p in zip(idx, ref))
        behind = '%.0f %%' % (100 * min(b for _, b in result))
    print('| %s | %s | %s | %s |' % (label, ' | '.join(cells), worst, behind))

print('<!-- section: trapezoid -->')
print('| push (`paper-rig-hw` unless said) | cylinder 1 | cylinder 2 | cylinder 3 | worst off Table 2 | PI behind y_d |')
print('|---|---|---|---|---|---|')
print('| Table 2 (rig), PI | 2.87 / 4.31 / 0.59 | 2.87 / 4.10 / 0.60 | 2.64 / 3.99 / 0.57 | | |')
row('smooth (septic), PI', run('smooth', hw, 'pi'), True)
for accel in (0.025, 0.05, 0.1, 0.5, 2.0):
    t_r, v = ramp(accel)
    label = 'trapezoid %g m/s² (ramps %.2f s, %.1f mm/s), PI' % (accel, t_r, v * 1e3)
    row(label, run('a%g' % accel, trapezoid(hw, accel), 'pi'), True)
wide = trapezoid(setting(hw, 'dead_band_v', '2.4'), 0.1)
row('trapezoid 0.1 m/s², dead band 2.4 V, PI', run('wide', wide, 'pi'), True)
print('| Table 2 (rig), NNOC | 0.51 / 3.95 / 0.74 | 0.55 / 4.44 / 0.89 | 0.44 / 2.31 / 0.42 | | |')
for tuning in ('paper', 'robust'):
    row('smooth (septic), NNOC %s' % tuning, run('smooth', hw, 'nnoc', tuning), False)
    row('trapezoid 0.1 m/s², NNOC %s' % tuning, run('a0.1', trapezoid(hw, 0.1), 'nnoc', tuning),
        False)

# The Se/Ae floor of an error that follows the reference until it reaches c and then stays at
# c, scored over the push plus 1 s, on each profile (100 mm in 4 s; 1 ms samples).
def smooth_mm(x):
    return 100.0 * x**4 * (35 - 84 * x + 70 * x**2 - 20 * x**3)

def trapezoid_mm(accel):
    t_r, v = ramp(accel)
    def y(x):
        t = x * duration_s
        if t < t_r:
            return 1e3 * 0.5 * (v / t_r) * t * t
        if t < duration_s - t_r:
            return 1e3 * v * (t - 0.5 * t_r)
        return 1e3 * (stroke_m - 0.5 * (v / t_r) * (duration_s - t) ** 2)
    return y

print('<!-- section: flat-error -->')
print('| profile | flat error c mm | Ae mm | Se mm | Se/Ae |')
print('|---|---|---|---|---|')
for label, yd in [('smooth', smooth_mm), ('trapezoid 0.1 m/s²', trapezoid_mm(0.1)),
                  ('trapezoid 0.025 m/s² (triangle)', trapezoid_mm(0.025))]:
    for c in (2.2, 2.87):
        e = [min(yd(min(k / 4000.0, 1.0)), c) for k in range(5000)]
        ae = sum(e) / len(e)
        se = (sum((v - ae) ** 2 for v in e) / len(e)) ** 0.5
        print('| %s | %.2f | %.2f | %.2f | %.2f |' % (label, c, ae, se, se / ae))
PY

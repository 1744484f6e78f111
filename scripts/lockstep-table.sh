#!/usr/bin/env bash
# docs/performance.md's lockstep tables: `longwall bench lockstep` (N = 1, 10, 50, 100, 200;
# 3000 ticks of the `face` preset per case; about 3 minutes), the ticks per second of the floor,
# the engine, iceoryx2 and the socket loop (section rates), and where a tick of the iceoryx2
# row goes at the largest N (section phases, from the stamps the plant and every support take).
# Usage: scripts/lockstep-table.sh [path/to/longwall] [OUT]   (OUT: a fresh directory that
# receives bench.json and bench.csv; a temporary one, removed after, when none is given);
# scripts/tables.py scripts/lockstep-table.sh writes them into the page, stamped.
source "$(dirname "$0")/common.sh"
out=${2:-$scratch}
"$bin" bench lockstep --out "$out" >&2
python3 - "$out/bench.json" <<'PY'
import json, sys
cases = json.load(open(sys.argv[1]))['results']
def n(x, digits=0):
    return '{:,.{}f}'.format(x, digits).replace(',', ' ')
print('<!-- section: rates -->')
print('| N | floor ticks/s | engine ticks/s (µs/support-tick) | iceoryx2 ticks/s (µs/support-tick) × floor | uds ticks/s (µs/support-tick) × floor | iceoryx2 tick p50 / p99 / max µs |')
print('|---|---|---|---|---|---|')
sizes = sorted({c['supports'] for c in cases})
at = {(c['transport'], c['supports']): c for c in cases}
for size in sizes:
    f, e, i, u = (at[(t, size)] for t in ('floor', 'engine', 'iceoryx2', 'uds'))
    print('| %d | %s | %s (%.2f) | %s (%.1f) %.2f | %s (%.1f) %.2f | %s / %s / %s |' % (
        size, n(f['ticks_per_s']), n(e['ticks_per_s']), e['support_tick_us'],
        n(i['ticks_per_s']), i['support_tick_us'], i['floor_ratio'],
        n(u['ticks_per_s']), u['support_tick_us'], u['floor_ratio'],
        n(i['p50_us']), n(i['p99_us']), n(i['max_us'])))
top = at[('iceoryx2', sizes[-1])]
p = top.get('phases')
if p:
    print('<!-- section: phases -->')
    print('| phase (iceoryx2, N = %d) | µs |' % sizes[-1])
    print('|---|---|')
    for key, label in [('plant_publish_us', 'plant: publish the slice'),
                       ('plant_wake_us', 'plant: wake the supports (one `FUTEX_WAKE`; the other core runs the woken meanwhile)'),
                       ('plant_record_us', 'plant: record the previous tick'),
                       ('plant_wait_us', 'plant: wait for the last done'),
                       ('plant_gather_us', 'plant: take the commands'),
                       ('plant_integrate_us', 'plant: integrate the face'),
                       ('support_wake_us', 'a support: woken, after the plant began the tick (mean)'),
                       ('support_receive_us', 'a support: receive'),
                       ('support_controller_us', 'a support: controller'),
                       ('support_publish_us', 'a support: publish'),
                       ('support_done_us', 'a support: done')]:
        v = p[key]
        print('| %s | %s |' % (label, n(v) if v >= 100 else '%.3g' % v))
PY

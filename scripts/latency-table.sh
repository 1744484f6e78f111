#!/usr/bin/env bash
# docs/performance.md's latency table: `longwall bench latency` (100 000 exchanges per case,
# about 15 s), one exchange of a tick (a one-entry measurement slice out, a command back) over
# iceoryx2 with the lockstep block (spinning first, and sleeping at once) and over a Unix
# socket, one way and round trip.
# Usage: scripts/latency-table.sh [path/to/longwall] [OUT]   (OUT: a fresh directory that
# receives bench.json and bench.csv; a temporary one, removed after, when none is given);
# scripts/tables.py scripts/latency-table.sh writes it into the page, stamped.
source "$(dirname "$0")/common.sh"
out=${2:-$scratch}
"$bin" bench latency --out "$out" >&2
python3 - "$out/bench.json" <<'PY'
import json, sys
cases = json.load(open(sys.argv[1]))['results']
names = {'iceoryx2': 'iceoryx2 + lockstep block', 'uds': 'Unix socket'}
waits = {'spin-then-futex': 'spin ≤ 100 µs, then futex', 'futex': 'futex only', 'blocking-read': 'blocking read'}
def g(x):
    return '{:,.3g}'.format(x).replace(',', ' ') if x < 1000 else '{:,.0f}'.format(x).replace(',', ' ')
print('| transport | wake | one-way p50 / p99 / p99.9 µs | round trip p50 / p99 / p99.9 / max µs |')
print('|---|---|---|---|')
keys = []
for c in cases:
    if (c['transport'], c['wake']) not in keys:
        keys.append((c['transport'], c['wake']))
for t, w in keys:
    one = next(c for c in cases if (c['transport'], c['wake']) == (t, w) and c['direction'] != 'round-trip')
    rt = next(c for c in cases if (c['transport'], c['wake']) == (t, w) and c['direction'] == 'round-trip')
    print('| %s | %s | %s / %s / %s | %s / %s / %s / %s |' % (
        names.get(t, t), waits.get(w, w), g(one['p50_us']), g(one['p99_us']), g(one['p999_us']),
        g(rt['p50_us']), g(rt['p99_us']), g(rt['p999_us']), g(rt['max_us'])))
PY

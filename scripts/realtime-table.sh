#!/usr/bin/env bash
# docs/performance.md's real-time table: three runs of
# `longwall bench realtime --supports 50 --rate 1000 --seconds 10` (about 15 s each): ticks
# per second held, deadline misses (support-ticks without their command in time), the loop
# latency (measurement published → every command in) and the command's age at use.
# Usage: scripts/realtime-table.sh [path/to/longwall] [RUNS]   (RUNS: 3);
# scripts/tables.py scripts/realtime-table.sh writes it into the page, stamped.
source "$(dirname "$0")/common.sh"
runs=${2:-3}
out=$scratch
for r in $(seq 1 "$runs"); do
  "$bin" bench realtime --supports 50 --rate 1000 --seconds 10 --out "$out/$r" >&2
done
python3 - "$out" "$runs" <<'PY'
import json, os, sys
out, runs = sys.argv[1], int(sys.argv[2])
print('| run | ticks/s | deadline misses | loop latency p50 / p99 / max µs | command age mean ticks | plant overruns |')
print('|---|---|---|---|---|---|')
misses = []
for r in range(1, runs + 1):
    c = json.load(open(os.path.join(out, str(r), 'bench.json')))['results'][0]
    misses.append(c['deadline_miss_pct'])
    print('| %d | %.0f | %.3f %% | %.0f / %.0f / %.0f | %.3f | %d |' % (
        r, c['ticks_per_s'], c['deadline_miss_pct'], c['p50_us'], c['p99_us'], c['max_us'],
        c['command_age_ticks_mean'], c['plant_overruns']))
misses.sort()
print('| median | | %.3f %% | | | |' % misses[len(misses) // 2])
PY

#!/usr/bin/env bash
# docs/performance.md's criterion table: runs the benches of the plant, the controllers, the
# engine and the wire (`cargo bench -p hydraulics --bench plant`, `-p control --bench
# controller`, `-p engine --bench engine`, `-p wire --bench wire`; about 6 minutes with the
# build) and prints each benchmark's median: per iteration, and per support-tick where the
# bench counts supports (its criterion throughput). Only the results this run wrote are read.
# Usage: scripts/bench-table.sh; scripts/tables.py scripts/bench-table.sh writes it into the
# page, stamped.
set -euo pipefail
cd "$(dirname "$0")/.."
target=${CARGO_TARGET_DIR:-target}
since=$(mktemp)
trap 'rm -f "$since"' EXIT
for b in hydraulics:plant control:controller engine:engine wire:wire; do
  cargo bench --quiet -p "${b%%:*}" --bench "${b#*:}" >&2
done
python3 - "$target/criterion" "$since" <<'PY'
import json, os, sys
root, since = sys.argv[1], os.path.getmtime(sys.argv[2])
rows = []
for dirpath, _, files in os.walk(root):
    if os.path.basename(dirpath) != 'new' or 'estimates.json' not in files:
        continue
    est = os.path.join(dirpath, 'estimates.json')
    if os.path.getmtime(est) < since:
        continue
    b = json.load(open(os.path.join(dirpath, 'benchmark.json')))
    ns = json.load(open(est))['median']['point_estimate']
    per = ''
    t = b.get('throughput') or {}
    if 'Elements' in t:
        per = '%.3g µs' % (ns / t['Elements'] / 1e3)
    name = b['group_id'] + ('/' + b['function_id'] if b.get('function_id') else '') + \
        ('/' + b['value_str'] if b.get('value_str') else '')
    rows.append((name, ns, per))
def shown(ns):
    return '%.3g ns' % ns if ns < 1e3 else '%.3g µs' % (ns / 1e3) if ns < 1e6 else '%.3g ms' % (ns / 1e6)
print('| benchmark | median per iteration | per support-tick |')
print('|---|---|---|')
for name, ns, per in sorted(rows):
    print('| `%s` | %s | %s |' % (name, shown(ns), per))
PY

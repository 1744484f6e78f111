#!/usr/bin/env python3
"""Reads an MCAP file of `longwall export DIR --mcap` with an independent reader (the `mcap`
package) and checks it against the run directory it came from: every message validates against
its channel's JSON Schema (`jsonschema`); every /support/<j> message equals support j's row of
trace.csv at the same place, value for value (a NaN is null); /face has one message per recorded
tick whose strokes are the trace's; /faults holds summary.json's degradations and recoveries at
their ticks' times; the `config` metadata holds config.toml as it is.
Usage: check-mcap.py RUN_DIR MCAP_FILE; prints what it checked, exits 1 on the first mismatch."""

import csv
import json
import math
import os
import sys

import jsonschema
from mcap.reader import make_reader


def fail(why):
    print('check-mcap: ' + why)
    sys.exit(1)


def main(run_dir, path):
    rows = {}
    with open(os.path.join(run_dir, 'trace.csv')) as f:
        reader = csv.reader(f)
        header = next(reader)
        for line in reader:
            rows.setdefault(int(line[header.index('support')]), []).append(line)
    summary = json.load(open(os.path.join(run_dir, 'summary.json')))
    kinds = {}
    seen = {}
    faults = []
    face = []
    with open(path, 'rb') as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages():
            doc = json.loads(message.data)
            if schema.encoding != 'jsonschema' or channel.message_encoding != 'json':
                fail('%s: not JSON with a JSON Schema' % channel.topic)
            validator = kinds.setdefault(schema.id, jsonschema.Draft202012Validator(json.loads(schema.data)))
            errors = list(validator.iter_errors(doc))
            if errors:
                fail('%s: %s' % (channel.topic, errors[0].message))
            if channel.topic.startswith('/support/'):
                j = int(channel.topic.rsplit('/', 1)[1])
                i = seen.get(j, 0)
                seen[j] = i + 1
                row = rows[j][i]
                for name, text in zip(header, row):
                    value = doc[name]
                    if name == 'active':
                        same = value == (text == '1')
                    elif name == 'support':
                        same = value == int(text)
                    else:
                        x = float(text)
                        same = value is None if math.isnan(x) else value == x
                    if not same:
                        fail('%s message %d: %s is %r, trace.csv has %s' % (channel.topic, i, name, value, text))
                if message.log_time != round(float(row[0]) * 1e9):
                    fail('%s message %d: log time %d for t = %s s' % (channel.topic, i, message.log_time, row[0]))
            elif channel.topic == '/face':
                face.append(doc)
            elif channel.topic == '/faults':
                faults.append(doc)
            else:
                fail('a channel no one asked for: %s' % channel.topic)
        for j, r in rows.items():
            if seen.get(j, 0) != len(r):
                fail('/support/%d: %d messages, trace.csv has %d rows' % (j, seen.get(j, 0), len(r)))
        recorded = min(len(r) for r in rows.values())
        if len(face) != recorded:
            fail('/face: %d messages for %d recorded ticks' % (len(face), recorded))
        for i, doc in enumerate(face):
            strokes = [float(rows[j][i][header.index('y_m')]) * 1e3 for j in sorted(rows)]
            if doc['y_mm'] != strokes:
                fail('/face message %d: y_mm differs from the trace' % i)
        dt = summary['dt_control_s']
        expected = sorted([('degraded', d['support'], d['tick'] * dt) for d in summary['faults']['degraded']] +
                          [('recovered', d['support'], d['tick'] * dt) for d in summary['faults']['recovered']],
                          key=lambda e: e[2])
        got = [(d['kind'], d['support'], d['t_s']) for d in faults if d['kind'] in ('degraded', 'recovered')]
        if got != expected:
            fail('/faults: %r, summary.json has %r' % (got, expected))
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        if meta.get('config', {}).get('config.toml') != open(os.path.join(run_dir, 'config.toml')).read():
            fail('the config metadata is not config.toml')
    print('ok: %d support messages, %d face, %d faults; every message valid against its schema' % (
        sum(seen.values()), len(face), len(faults)))


if __name__ == '__main__':
    if len(sys.argv) != 3:
        print(__doc__)
        sys.exit(2)
    main(sys.argv[1], sys.argv[2])

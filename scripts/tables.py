#!/usr/bin/env python3
"""Writes the tables of docs/ from the scripts that measure them, and stamps each one.

Every table of figures in docs/results.md and docs/performance.md sits in a block that names
the script which writes it:

    <!-- table: scripts/face-tables.sh table2 -->
    | ... |
    *Written by `scripts/face-tables.sh` on 2 × AMD EPYC, 2026-12-24, commit 7cafbd2.*
    <!-- /table -->

`scripts/tables.py SCRIPT [ARGS...]` runs SCRIPT with ARGS, splits what it prints into its
sections (a line `<!-- section: NAME -->` starts one; a script without such lines prints one
section with no name), and replaces the body of every block of docs/*.md that names SCRIPT and
the section with the section and a stamp: the machine (nproc, the CPU model), the date (UTC)
and the commit the script starts from, marked when tracked files other than Markdown pages
differ from it. The stamp has this one
home. A section no block takes, or a block of SCRIPT whose section the run did not print, is an
error, and no file is written then.

Tables that describe rather than measure (a preset's parts, the modes) sit in a block
`<!-- table: described -->`; tests/docs.rs checks that every table of the two pages sits in a
block of one kind or the other, and that every script block carries a stamp.
"""

import datetime
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BLOCK = re.compile(r'^<!-- table: (\S+)(?: (\S+))? -->\n(.*?)^<!-- /table -->\n', re.S | re.M)
SECTION = re.compile(r'^<!-- section: (\S+) -->$')


def machine():
    model = 'unknown CPU'
    try:
        with open('/proc/cpuinfo') as f:
            for line in f:
                if line.startswith('model name'):
                    model = line.split(':', 1)[1].strip()
                    break
    except OSError:
        pass
    return '%d × %s' % (os.cpu_count() or 0, model)


def commit():
    def git(*args):
        return subprocess.run(['git', *args], cwd=ROOT, capture_output=True, text=True,
                              check=True).stdout.strip()
    try:
        sha = git('rev-parse', '--short', 'HEAD')
        # Pages do not change a figure: only code, configs and scripts mark the stamp.
        changed = [line for line in git('status', '--porcelain', '--untracked-files=no').splitlines()
                   if not line[3:].endswith('.md')]
    except (OSError, subprocess.CalledProcessError):
        return 'no git commit'
    return 'commit %s%s' % (sha, ' with uncommitted changes' if changed else '')


def sections(output):
    found, name, lines = {}, '', []
    for line in output.splitlines():
        m = SECTION.match(line)
        if m:
            if name or any(l.strip() for l in lines):
                found[name] = lines
            name, lines = m.group(1), []
        else:
            lines.append(line)
    if name or any(l.strip() for l in lines):
        found[name] = lines
    return {k: '\n'.join(v).strip('\n') for k, v in found.items()}


def main(argv):
    if len(argv) < 2 or argv[1] in ('-h', '--help'):
        print(__doc__.strip())
        return 0 if len(argv) >= 2 else 2
    script = os.path.relpath(os.path.abspath(argv[1]), ROOT)
    if not os.path.isfile(os.path.join(ROOT, script)):
        print('tables.py: no script %s' % script, file=sys.stderr)
        return 2
    # The stamp is of the tree the script starts from, and of the day it starts.
    started = datetime.datetime.now(datetime.timezone.utc)
    command = ' '.join([script, *argv[2:]])
    stamp = '*Written by `%s` on %s, %s, %s.*' % (
        command, machine(), started.strftime('%Y-%m-%d'), commit())
    run = subprocess.run([os.path.join(ROOT, script), *argv[2:]], cwd=ROOT, stdout=subprocess.PIPE,
                         text=True)
    if run.returncode != 0:
        print('tables.py: %s exited with %d; no table written' % (script, run.returncode),
              file=sys.stderr)
        return 1
    printed = sections(run.stdout)

    docs = os.path.join(ROOT, 'docs')
    texts, taken = {}, set()
    for name in sorted(os.listdir(docs)):
        if not name.endswith('.md'):
            continue
        path = os.path.join(docs, name)
        text = open(path).read()

        def fill(m):
            if m.group(1) != script:
                return m.group(0)
            section = m.group(2) or ''
            if section not in printed:
                raise SystemExit('tables.py: docs/%s has a block for %s %s, which the script did '
                                 'not print' % (name, script, section or '(no section)'))
            taken.add(section)
            head = '<!-- table: %s%s -->\n' % (script, ' ' + section if section else '')
            return '%s%s\n\n%s\n<!-- /table -->\n' % (head, printed[section], stamp)

        new = BLOCK.sub(fill, text)
        if new != text:
            texts[path] = new
    left = sorted(set(printed) - taken)
    if left:
        print('tables.py: no block in docs/ takes %s section(s) %s' % (
            script, ', '.join(s or '(no section)' for s in left)), file=sys.stderr)
        return 1
    for path, text in texts.items():
        with open(path, 'w') as f:
            f.write(text)
        print('wrote %s' % os.path.relpath(path, ROOT))
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))

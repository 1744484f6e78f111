#!/usr/bin/env bash
# The house rules CI checks beyond fmt and clippy (docs/architecture.md):
# - no module of a crate imports another in a circle;
# - no source file is over 450 lines, its tests aside (a trailing #[cfg(test)] module, tests/);
# - the runtime binaries (package `runtime`) link none of the tools' crates, and not Zenoh
#   (only `longwall-host`, package `host`, does);
# - `unsafe` appears only in the `sys` crate, and no other package allows it.
set -euo pipefail
cd "$(dirname "$0")/.."

python3 scripts/module-cycles.py

long=$(git ls-files '*.rs' | grep -v -E '(^|/)tests/' | while read -r f; do
  n=$(awk '/^#\[cfg\(test\)\]/{exit} {c++} END{print c+0}' "$f")
  [ "$n" -gt 450 ] && echo "$f: $n lines before its tests"
done || true)
if [ -n "$long" ]; then
  echo "source files over 450 lines:"; echo "$long"; exit 1
fi
echo "no source file over 450 lines"

tools=$(cargo tree -p runtime -e normal --prefix none 2>/dev/null | grep -E '^(plotters|indicatif|hdrhistogram|ratatui|mcap) ' | sort -u || true)
if [ -n "$tools" ]; then
  echo "the runtime links tool crates: $tools"; exit 1
fi
echo "the runtime links no tool crate"

if cargo tree -p runtime -e normal --prefix none 2>/dev/null | grep -q -E '^zenoh '; then
  echo "the runtime (the plant, the supports) links zenoh: only package host may"; exit 1
fi
echo "the plant and the supports do not link zenoh"

# Code, not comments: a line whose first non-blank characters are `//` is a comment.
unsafe_lines=$(git ls-files '*.rs' | grep -v '^crates/sys/' | xargs grep -n -E '\bunsafe\b' \
  | grep -v -E '^[^:]+:[0-9]+:[[:space:]]*//' || true)
allowing=$(git ls-files '*Cargo.toml' | grep -v '^crates/sys/' \
  | xargs grep -l -E 'unsafe_code[[:space:]]*=[[:space:]]*"(allow|warn)"' || true)
if [ -n "$unsafe_lines$allowing" ]; then
  echo "unsafe outside crates/sys:"; echo "$unsafe_lines"; echo "$allowing"; exit 1
fi
echo "unsafe only in crates/sys"

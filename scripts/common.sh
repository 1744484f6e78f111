# What the table scripts share; each sources it first (`source "$(dirname "$0")/common.sh"`):
# strict mode, the repository as the working directory, `bin` (the script's first argument, or
# target/release/longwall) checked to be there, and `scratch`, a temporary directory removed
# when the script exits.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bin=${1:-target/release/longwall}
[[ -x $bin ]] || { echo "build first: cargo build --release (or pass the binary)" >&2; exit 1; }
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

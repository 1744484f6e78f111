#!/usr/bin/env bash
# Install the longwall units for a face of N supports: a system user `longwall`, the binaries,
# the config (which must have N supports), the units, and one longwall-support@<j> per support
# wanted by longwall-face.target.
#   sudo deploy/systemd/install.sh N [CONFIG]
# With `[[hosts]]` in CONFIG this host is the first of them: the plant, that host's range of
# supports and longwall-gateway.service. On another host of the face (a `[[hosts]]` entry other
# than the first): the user, the binaries, the config and longwall-host@NAME, enabled.
#   sudo deploy/systemd/install.sh --host NAME CONFIG
# The binaries come from ${CARGO_TARGET_DIR:-target}/release (build them with
# `cargo build --release --bins` first).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin=${CARGO_TARGET_DIR:-target}/release
for b in longwall longwall-plant longwall-support longwall-host; do
  [ -x "$bin/$b" ] || { echo "install.sh: $bin/$b is missing: run \`cargo build --release --bins\` first" >&2; exit 1; }
done

# What every host gets: the user, the binaries, the config, iceoryx2's config, the environment.
install_common() {
  id -u longwall >/dev/null 2>&1 || useradd --system --no-create-home --home-dir /var/lib/longwall --shell /usr/sbin/nologin longwall
  install -m 0755 "$bin/longwall" "$bin/longwall-plant" "$bin/longwall-support" "$bin/longwall-host" /usr/local/bin/
  install -d /etc/longwall
  install -m 0644 "$1" /etc/longwall/face.toml
  install -d /etc/iceoryx2
  install -m 0644 "$here/../iceoryx2.toml" /etc/iceoryx2/iceoryx2.toml
  [ -f /etc/longwall/longwall.env ] || install -m 0644 "$here/longwall.env" /etc/longwall/longwall.env
}

# On a TLS face, host $2's key (in [hosts_link] certificate_dir of the installed config $1)
# readable by the face's user only: `longwall certs` writes it 0600 for whoever ran it.
own_key() {
  local dir
  dir=$("$bin/longwall" sim "$1" --print-config | awk -F ' = ' '/^certificate_dir = / {gsub(/"/, "", $2); print $2}')
  [ -n "$dir" ] || return 0
  if [ -f "$dir/$2.key" ]; then
    chown longwall:longwall "$dir/$2.key"
    chmod 0600 "$dir/$2.key"
  else
    echo "install.sh: no key $dir/$2.key yet: put this host's $2.crt and $2.key there (\`longwall certs\` makes them; docs/security.md) and run install.sh again" >&2
  fi
}

# The config's [[hosts]] in their order, as the binaries resolve it: "name first last" per host.
hosts_of() {
  "$bin/longwall" sim "$1" --print-config | awk '
    /^\[\[hosts\]\]/ {h = 1; next}
    /^\[/ {h = 0}
    h && /^name = / {gsub(/"/, "", $3); name = $3}
    h && /^supports = / {gsub(/[\[\],]/, " "); print name, $3, $4}'
}

if [ "${1:-}" = --host ]; then
  name=${2:?usage: install.sh --host NAME CONFIG}
  config=${3:?usage: install.sh --host NAME CONFIG}
  "$bin/longwall" check "$config" >/dev/null || exit 1
  hosts=$(hosts_of "$config" | cut -d ' ' -f 1)
  first=$(echo "$hosts" | head -n 1)
  if ! echo "$hosts" | grep -qx -- "$name"; then
    echo "install.sh: $config has no host \`$name\` in its [[hosts]] (it lists: $(echo $hosts | tr ' ' ','))" >&2
    exit 1
  fi
  if [ "$name" = "$first" ]; then
    echo "install.sh: host \`$name\` runs the plant: install it with \`install.sh N $config\`, not --host" >&2
    exit 1
  fi
  install_common "$config"
  own_key /etc/longwall/face.toml "$name"
  install -m 0644 "$here/longwall-host@.service" /etc/systemd/system/
  systemctl daemon-reload
  systemctl enable "longwall-host@$name.service"
  echo "installed host $name of $config: systemctl start longwall-host@$name.service"
  exit 0
fi

n=${1:?usage: install.sh N [CONFIG], or install.sh --host NAME CONFIG}
config=${2:-deploy/presets/face.toml}
case $n in ''|*[!0-9]*) echo "install.sh: N must be a number of supports, got '$n'" >&2; exit 1;; esac
# The config is checked by the binaries themselves, and must be for N supports.
checked=$("$bin/longwall" check "$config") || exit 1
supports=$(echo "$checked" | sed -n 's/.*, \([0-9]*\) supports\{0,1\},.*/\1/p')
if [ "$supports" != "$n" ]; then
  echo "install.sh: $config is a face of $supports supports, not $n: set face.supports = $n (and its duration) or install $supports" >&2
  exit 1
fi
# A face across hosts: this host (the first of [[hosts]]) runs the plant, its own range of
# supports and the gateway; every other host runs longwall-host@NAME (install.sh --host).
first=0 last=$((n - 1)) gateway=
plant_host=$(hosts_of "$config" | head -n 1)
if [ -n "$plant_host" ]; then
  read -r _ first last <<<"$plant_host"
  gateway=longwall-gateway.service
fi
install_common "$config"
[ -z "$gateway" ] || own_key /etc/longwall/face.toml "$(hosts_of "$config" | head -n 1 | cut -d ' ' -f 1)"
install -d /etc/systemd/system/longwall-face.target.wants
install -m 0644 "$here"/longwall-plant.service "$here"/longwall-support@.service "$here"/longwall-gateway.service "$here"/longwall-face.target /etc/systemd/system/
ln -sf /etc/systemd/system/longwall-plant.service /etc/systemd/system/longwall-face.target.wants/
[ -z "$gateway" ] || ln -sf "/etc/systemd/system/$gateway" /etc/systemd/system/longwall-face.target.wants/
for ((j = first; j <= last; j++)); do
  ln -sf /etc/systemd/system/longwall-support@.service "/etc/systemd/system/longwall-face.target.wants/longwall-support@$j.service"
done
systemctl daemon-reload
if [ -n "$gateway" ]; then
  echo "installed the plant's host of a face of $n supports (supports $first..=$last and the gateway here; install.sh --host NAME $config on the others): systemctl start longwall-face.target"
else
  echo "installed a face of $n supports: systemctl start longwall-face.target"
fi

#!/usr/bin/env bash
# Install the longwall units for a face of N supports: the binaries, the units, and one
# longwall-support@<j> per support wanted by longwall-face.target.
#   sudo deploy/systemd/install.sh N [CONFIG]
set -euo pipefail
n=${1:?usage: install.sh N [CONFIG]}
config=${2:-deploy/presets/face.toml}
here=$(cd "$(dirname "$0")" && pwd)
install -m 0755 target/release/longwall target/release/longwall-plant target/release/longwall-support /usr/local/bin/
install -d /etc/longwall /etc/systemd/system/longwall-face.target.wants
install -m 0644 "$config" /etc/longwall/face.toml
install -d /etc/iceoryx2
install -m 0644 "$here/../iceoryx2.toml" /etc/iceoryx2/iceoryx2.toml
[ -f /etc/longwall/longwall.env ] || install -m 0644 "$here/longwall.env" /etc/longwall/longwall.env
install -m 0644 "$here"/longwall-plant.service "$here"/longwall-support@.service "$here"/longwall-face.target /etc/systemd/system/
ln -sf /etc/systemd/system/longwall-plant.service /etc/systemd/system/longwall-face.target.wants/
for ((j = 0; j < n; j++)); do
  ln -sf /etc/systemd/system/longwall-support@.service "/etc/systemd/system/longwall-face.target.wants/longwall-support@$j.service"
done
systemctl daemon-reload
echo "installed a face of $n supports: systemctl start longwall-face.target"

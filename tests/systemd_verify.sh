#!/usr/bin/env bash
# systemd-analyze accepts the unit (with ExecStart pointing at this build's sprayd), and its
# security exposure stays low.
set -euo pipefail
unit_in=$1 sprayd=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
sed "s|^ExecStart=[^ ]*sprayd|ExecStart=$sprayd|" "$unit_in" >"$tmp/sprayd.service"
systemd-analyze verify "$tmp/sprayd.service"
out=$(systemd-analyze security --offline=true "$tmp/sprayd.service" 2>&1 | tail -1)
echo "$out"
level=$(sed -n 's/.*exposure level for sprayd.service: \([0-9.]*\).*/\1/p' <<<"$out")
awk -v l="$level" 'BEGIN { exit !(l != "" && l < 3.0) }' || { echo "exposure $level is not below 3.0"; exit 1; }

#!/usr/bin/env bash
# `cmake --install` puts everything in its FHS place, and CPack makes a .deb with the unit,
# sysusers, tmpfiles and the configuration as a conffile. Uses the build it is given.
set -euo pipefail
build=$1
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
prefix=$(sed -n 's/^CMAKE_INSTALL_PREFIX:PATH=//p' "$build/CMakeCache.txt")
[ "$prefix" = /usr ] || { echo "this check needs a build configured for /usr (it is $prefix)"; exit 0; }
DESTDIR="$tmp/root" cmake --install "$build" >/dev/null
for f in usr/sbin/sprayd usr/bin/sprayctl usr/bin/spraybench etc/sprayd/sprayd.toml \
         usr/lib/systemd/system/sprayd.service usr/lib/sysusers.d/sprayd.conf \
         usr/lib/tmpfiles.d/sprayd.conf usr/share/sprayd/scenarios/field.toml \
         usr/share/doc/sprayd/README.md usr/share/doc/sprayd/MODEL.md; do
  [ -e "$tmp/root/$f" ] || { echo "missing after install: /$f"; exit 1; }
done
grep '^ExecStart=/usr/sbin/sprayd ' "$tmp/root/usr/lib/systemd/system/sprayd.service" >/dev/null
cpack -G DEB --config "$build/CPackConfig.cmake" -B "$tmp/pkg" >/dev/null
deb=$(ls "$tmp/pkg"/sprayd_*.deb)
dpkg-deb -c "$deb" >"$tmp/contents"
grep './usr/lib/systemd/system/sprayd.service' "$tmp/contents" >/dev/null
grep './usr/lib/sysusers.d/sprayd.conf' "$tmp/contents" >/dev/null
grep './etc/sprayd/sprayd.toml' "$tmp/contents" >/dev/null
dpkg-deb -I "$deb" conffiles | grep -x '/etc/sprayd/sprayd.toml' >/dev/null
dpkg-deb -I "$deb" postinst | grep systemd-sysusers >/dev/null
echo "installed and packaged: $(basename "$deb")"

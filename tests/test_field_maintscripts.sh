#!/usr/bin/env bash
# The .deb's maintainer scripts do what Debian policy and debhelper's dh_installsystemd do:
# a first install makes the user and directories, enables and starts the unit; an upgrade
# restarts it; an administrator's disable is kept; removal stops and masks it; a purge removes
# sprayd's state (/var/lib/sprayd) and forgets the unit. The scripts run for real, under sh,
# in a private mount namespace where systemctl, deb-systemd-helper, deb-systemd-invoke,
# systemd-sysusers and systemd-tmpfiles are stubs that note how they are called and /run and
# /var/lib are scratch tmpfs: the machine's own services and state are not touched.
# Needs root and unshare; exits 77 (skipped) without them.
# Arguments: the source directory.
set -u
src=$1
fail=0
for s in postinst prerm postrm; do
  sh -n "$src/packaging/$s" || { echo "packaging/$s: sh -n fails"; fail=1; }
done
[ "$fail" -eq 0 ] || exit 1
[ "$(id -u)" -eq 0 ] || { echo "skipped: the namespace needs root (sh -n passed)"; exit 77; }
unshare -m --propagation private true 2>/dev/null \
  || { echo "skipped: cannot make a private mount namespace (sh -n passed)"; exit 77; }

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cat >"$tmp/stub" <<'STUB'
#!/bin/sh
echo "$(basename "$0") $*" >>"$STUB_LOG"
# was-enabled: as deb-systemd-helper answers for a first install (true) or after an
# administrator's `systemctl disable` (false).
case " $* " in *" was-enabled "*) exit "${STUB_WAS_ENABLED:-0}" ;; esac
exit 0
STUB
chmod 755 "$tmp/stub"

cat >"$tmp/inner.sh" <<'INNER'
set -u
src=$1 tmp=$2
for c in systemctl deb-systemd-helper deb-systemd-invoke systemd-sysusers systemd-tmpfiles; do
  p=$(command -v "$c") || { echo "$c is not installed: cannot stand a stub in for it"; exit 1; }
  mount --bind "$tmp/stub" "$p" || exit 1
done
mount -t tmpfs tmpfs /run && mkdir -p /run/systemd/system || exit 1
mount -t tmpfs tmpfs /var/lib || exit 1
export STUB_LOG
run() {  # NAME SCRIPT ARGS...: the script's calls in $tmp/NAME.calls
  local name=$1 script=$2; shift 2
  STUB_LOG=$tmp/$name.calls; : >"$STUB_LOG"
  sh -e "$src/packaging/$script" "$@" || echo "exit $?" >>"$STUB_LOG"
}
run install postinst configure
STUB_WAS_ENABLED=1 run disabled postinst configure 0.0.9
run upgrade postinst configure 0.0.9
run prerm_upgrade prerm upgrade 0.1.1
run prerm_remove prerm remove
run remove postrm remove
mkdir -p /var/lib/sprayd && echo rows >/var/lib/sprayd/history.db
run purge postrm purge
[ -e /var/lib/sprayd ] && echo "/var/lib/sprayd still there" >>"$tmp/purge.calls"
exit 0
INNER
timeout 30 unshare -m --propagation private bash "$tmp/inner.sh" "$src" "$tmp" \
  || { echo "the run in the private namespace failed"; exit 1; }

expect() {  # NAME: the calls, in order, on stdin
  if ! diff -u - "$tmp/$1.calls" >"$tmp/$1.diff"; then
    echo "$1: the calls differ from policy's (- expected, + made):"; cat "$tmp/$1.diff"; fail=1
  fi
}
expect install <<'CALLS'
systemd-sysusers sprayd.conf
systemd-tmpfiles --create sprayd.conf
deb-systemd-helper unmask sprayd.service
deb-systemd-helper --quiet was-enabled sprayd.service
deb-systemd-helper enable sprayd.service
systemctl --system daemon-reload
deb-systemd-invoke start sprayd.service
CALLS
expect disabled <<'CALLS'
systemd-sysusers sprayd.conf
systemd-tmpfiles --create sprayd.conf
deb-systemd-helper unmask sprayd.service
deb-systemd-helper --quiet was-enabled sprayd.service
deb-systemd-helper update-state sprayd.service
systemctl --system daemon-reload
deb-systemd-invoke restart sprayd.service
CALLS
expect upgrade <<'CALLS'
systemd-sysusers sprayd.conf
systemd-tmpfiles --create sprayd.conf
deb-systemd-helper unmask sprayd.service
deb-systemd-helper --quiet was-enabled sprayd.service
deb-systemd-helper enable sprayd.service
systemctl --system daemon-reload
deb-systemd-invoke restart sprayd.service
CALLS
expect prerm_upgrade </dev/null
expect prerm_remove <<'CALLS'
deb-systemd-invoke stop sprayd.service
CALLS
expect remove <<'CALLS'
systemctl --system daemon-reload
deb-systemd-helper mask sprayd.service
CALLS
expect purge <<'CALLS'
systemctl --system daemon-reload
deb-systemd-helper purge sprayd.service
deb-systemd-helper unmask sprayd.service
CALLS
[ "$fail" -eq 0 ] && echo "maintainer scripts: install, upgrade, a kept disable, remove and purge call what policy says"
exit "$fail"

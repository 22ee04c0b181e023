#!/usr/bin/env bash
# `cmake --install` puts everything in its FHS place, and CPack makes the .deb packages: sprayd
# (unit, sysusers, tmpfiles, the site's configuration as a conffile, manual pages, bash
# completion, copyright and changelog), spraybench on its own, and their debug symbols. lintian
# (when installed; scripts/setup installs it) must print no error and no warning on them.
# Uses the build it is given.
set -euo pipefail
build=$1
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
prefix=$(sed -n 's/^CMAKE_INSTALL_PREFIX:PATH=//p' "$build/CMakeCache.txt")
[ "$prefix" = /usr ] || { echo "this check needs a build configured for /usr (it is $prefix)"; exit 0; }
fail() { echo "$*"; exit 1; }
DESTDIR="$tmp/root" cmake --install "$build" >/dev/null
for f in usr/sbin/sprayd usr/bin/sprayctl usr/bin/spraytop usr/bin/spraybench etc/sprayd/sprayd.toml \
         usr/share/sprayd/sprayd.toml usr/lib/systemd/system/sprayd.service \
         usr/lib/sysusers.d/sprayd.conf usr/lib/tmpfiles.d/sprayd.conf \
         usr/share/sprayd/scenarios/field.toml usr/share/doc/sprayd/README.md \
         usr/share/doc/sprayd/MODEL.md usr/share/doc/sprayd/copyright usr/share/doc/sprayd/changelog.gz \
         usr/share/man/man8/sprayd.8.gz usr/share/man/man1/sprayctl.1.gz \
         usr/share/man/man1/spraytop.1.gz usr/share/man/man1/spraybench.1.gz \
         usr/share/man/man5/sprayd.toml.5.gz usr/share/bash-completion/completions/sprayctl; do
  [ -e "$tmp/root/$f" ] || fail "missing after install: /$f"
done
grep '^ExecStart=/usr/sbin/sprayd ' "$tmp/root/usr/lib/systemd/system/sprayd.service" >/dev/null
# The installed documents speak of the installed system, not of a source tree.
if grep -rln 'build/bin\|scripts/' "$tmp/root/usr/share/doc/sprayd"; then
  fail "installed documents point at build/bin or scripts/ (above)"
fi
# The conffile holds only what a site changes; the defaults file holds every key.
site=$(grep -c '^[a-z_]* *=' "$tmp/root/etc/sprayd/sprayd.toml")
all=$(grep -c '^[a-z_]* *=' "$tmp/root/usr/share/sprayd/sprayd.toml")
[ "$site" -lt 10 ] && [ "$all" -gt 100 ] || fail "conffile has $site keys set, defaults file $all"
"$tmp/root/usr/sbin/sprayd" --check-config "$tmp/root/etc/sprayd/sprayd.toml" >/dev/null \
  || fail "the installed /etc/sprayd/sprayd.toml does not pass --check-config"
# The completion offers the commands.
cat >"$tmp/complete.sh" <<'SH'
source /usr/share/bash-completion/bash_completion 2>/dev/null
# Without the bash-completion package, its one function the script calls, reduced to what it does.
type _init_completion >/dev/null 2>&1 || _init_completion() {
  words=("${COMP_WORDS[@]}"); cword=$COMP_CWORD; cur=${COMP_WORDS[COMP_CWORD]}
  prev=${COMP_WORDS[COMP_CWORD-1]}
}
source "$1"
COMP_WORDS=(sprayctl st); COMP_CWORD=1; _sprayctl; printf '%s\n' "${COMPREPLY[@]}"
COMP_WORDS=(sprayctl mode ''); COMP_CWORD=2; _sprayctl; printf '%s\n' "${COMPREPLY[@]}"
COMP_WORDS=(sprayctl export --job 1 --format ''); COMP_CWORD=5; _sprayctl; printf 'job:%s\n' "${COMPREPLY[@]}"
SH
bash "$tmp/complete.sh" "$tmp/root/usr/share/bash-completion/completions/sprayctl" >"$tmp/completion" 2>&1 || true
grep -qx status "$tmp/completion" || fail "bash completion does not offer status for 'sprayctl st'"
grep -qx manual "$tmp/completion" || fail "bash completion does not offer manual for 'sprayctl mode '"
for f in isoxml geojson shapefile report; do
  grep -qx "job:$f" "$tmp/completion" || fail "bash completion does not offer $f for 'sprayctl export --job 1 --format '"
done
grep -qx "job:csv" "$tmp/completion" && fail "bash completion offers csv, a table's format, for a job"

cpack -G DEB --config "$build/CPackConfig.cmake" -B "$tmp/pkg" >/dev/null
deb=$(ls "$tmp/pkg"/sprayd_*.deb) bench=$(ls "$tmp/pkg"/spraybench_*.deb)
ls "$tmp/pkg"/sprayd-dbgsym_*.*deb >/dev/null || fail "no sprayd-dbgsym package"
dpkg-deb -c "$deb" >"$tmp/contents"
for f in ./usr/lib/systemd/system/sprayd.service ./usr/lib/sysusers.d/sprayd.conf \
         ./etc/sprayd/sprayd.toml ./usr/share/man/man8/sprayd.8.gz; do
  grep -F "$f" "$tmp/contents" >/dev/null || fail "$f not in $(basename "$deb")"
done
grep -F spraybench "$tmp/contents" | grep -v dbgsym && fail "spraybench is in the sprayd package"
dpkg-deb -f "$deb" Depends | grep -w systemd >/dev/null || fail "sprayd does not depend on systemd"
maintainer=$(sed -n 's/^SPRAYD_MAINTAINER:STRING=//p' "$build/CMakeCache.txt")
for p in "$deb" "$bench"; do
  [ "$(dpkg-deb -f "$p" Maintainer)" = "$maintainer" ] \
    || fail "$(basename "$p"): Maintainer is \"$(dpkg-deb -f "$p" Maintainer)\", not -DSPRAYD_MAINTAINER's \"$maintainer\""
done
dpkg-deb -f "$deb" Depends | grep -w libbenchmark && fail "sprayd pulls Google Benchmark"
dpkg-deb -I "$deb" conffiles | grep -x '/etc/sprayd/sprayd.toml' >/dev/null
dpkg-deb -I "$deb" postinst | grep systemd-sysusers >/dev/null
dpkg-deb -I "$deb" postinst | grep 'deb-systemd-helper enable' >/dev/null
dpkg-deb -I "$deb" postrm | grep 'rm -rf /var/lib/sprayd' >/dev/null
# Stripped, with the symbols in the -dbgsym package.
mkdir "$tmp/x" && dpkg-deb -x "$deb" "$tmp/x"
file "$tmp/x/usr/sbin/sprayd" | grep -q 'not stripped' && fail "/usr/sbin/sprayd is not stripped"
if command -v lintian >/dev/null; then
  lintian --fail-on error,warning "$deb" "$bench" "$tmp/pkg"/*-dbgsym_*.ddeb \
    >"$tmp/lintian" 2>&1 || { cat "$tmp/lintian"; fail "lintian: errors or warnings (above)"; }
  echo "lintian: $(grep -c . "$tmp/lintian" || true) lines, no error or warning"
  sed 's/^/  /' "$tmp/lintian"
else
  echo "lintian is not installed (scripts/setup installs it): not run"
fi
echo "installed and packaged: $(basename "$deb") $(basename "$bench")"

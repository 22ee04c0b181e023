#!/usr/bin/env bash
# A usage error exits 2 from every program (README.md, the manual pages), not with CLI11's own
# codes (105-109); `--version` on every program prints its name and release and exits 0.
# Arguments: the bin directory. No daemon is needed: each line is refused before connecting
# (sprayd before it opens anything).
set -u
bin=$1 fail=0
while IFS= read -r line; do
  # shellcheck disable=SC2086  # the words of the line are the arguments
  "$bin"/$line >/dev/null 2>&1
  rc=$?
  [ "$rc" -eq 2 ] || { echo "$line: exit $rc, not 2"; fail=1; }
done <<'LINES'
sprayctl staus
sprayctl watch --hz 0
sprayctl --socket /nonexistent/s.sock set pressure three
sprayctl job start --bogus
sprayctl --bogus status
spraybench sim --duration x
spraybench nosuch
spraybench --bogus
spraytop --units furlongs
spraytop --bogus
spraytop --socket
sprayd --bogus
sprayd --log-level loud
sprayd --speed-replay-rate fast
sprayd --speed-replay-rate 0
sprayd --scenario /nonexistent/scenario.toml
sprayd --check-config /nonexistent/sprayd.toml
sprayd --socket
sprayd extra-word
LINES
release=$(sed -n 's/^project(sprayd VERSION \([0-9.]*\).*/\1/p' "$(dirname "$0")/../CMakeLists.txt")
for prog in sprayd sprayctl spraytop spraybench; do
  out=$("$bin/$prog" --version 2>&1)
  rc=$?
  [ "$rc" -eq 0 ] || { echo "$prog --version: exit $rc, not 0"; fail=1; }
  case "$out" in
    "$prog $release"*) ;;
    *) echo "$prog --version printed \"$out\", not \"$prog $release...\""; fail=1 ;;
  esac
done
[ "$fail" -eq 0 ] && echo "every usage error exited 2; every --version printed its release"
exit "$fail"

#!/usr/bin/env bash
# A usage error exits 2 from every program (README.md), not with CLI11's own codes (105-109).
# Arguments: the bin directory. No daemon is needed: each line is refused before connecting.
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
spraybench sim --duration x
spraybench nosuch
spraytop --units furlongs
LINES
[ "$fail" -eq 0 ] && echo "every usage error exited 2"
exit "$fail"

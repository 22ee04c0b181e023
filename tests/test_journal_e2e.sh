#!/usr/bin/env bash
# sprayd on a real journal: native entries with PRIORITY=, MESSAGE= and sprayd's fields
# (SPRAYD_EVENT=, SPRAYD_BACKEND=, SPRAYD_MODE=, SPRAYD_ALARM=) when stderr is the journal's
# stream that $JOURNAL_STREAM names; plain "sprayd: ..." lines on a stderr redirected to a file
# though $JOURNAL_STREAM is set. A systemd-journald of its own runs in a private mount
# namespace (tmpfs over /run and /var/log/journal): the machine's journal is not touched.
# Needs root and unshare; exits 77 (skipped) without them.
# Arguments: the bin directory.
set -u
bin=$1
[ "$(id -u)" -eq 0 ] || { echo "skipped: a journald of its own needs root"; exit 77; }
journald=/lib/systemd/systemd-journald
[ -x "$journald" ] && command -v journalctl >/dev/null && command -v systemd-cat >/dev/null \
  || { echo "skipped: systemd-journald, journalctl or systemd-cat is not installed"; exit 77; }
unshare -m --propagation private true 2>/dev/null \
  || { echo "skipped: cannot make a private mount namespace here"; exit 77; }

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cat >"$tmp/alarm.toml" <<'TOML'
name = "journal"
duration_s = 30.0
[[fault]]
t_s = 1.0
duration_s = 1.0
kind = "pressure_open"
TOML

# Runs inside the namespace; prints what failed, exits non-zero then.
cat >"$tmp/inner.sh" <<'INNER'
set -u
bin=$1 tmp=$2 journald=$3
mount -t tmpfs tmpfs /run && mount -t tmpfs tmpfs /var/log/journal 2>/dev/null
mkdir -p /run/systemd/journal
"$journald" & jpid=$!
for _ in $(seq 100); do [ -S /run/systemd/journal/stdout ] && break; sleep 0.05; done
[ -S /run/systemd/journal/stdout ] || { echo "journald did not start"; exit 1; }
# On the journal's stream, with $JOURNAL_STREAM naming it (as systemd sets it for a unit).
systemd-cat -t sprayd-stream sh -c 'JOURNAL_STREAM=$(stat -L -c %d:%i /proc/self/fd/2) exec "$@"' \
  sprayd "$bin/sprayd" --sim --no-rt --scenario "$tmp/alarm.toml" --socket "$tmp/s.sock" \
  --db "$tmp/h.db" & cat_pid=$!
"$bin/sprayctl" --socket "$tmp/s.sock" wait --timeout 20 >/dev/null || { echo "no socket"; exit 1; }
"$bin/sprayctl" --socket "$tmp/s.sock" mode pressure >/dev/null
sleep 2.5  # the scenario's pressure_open fault at 1 s, for 1 s
kill -TERM "$cat_pid"  # systemd-cat and sh exec: this is sprayd
wait "$cat_pid"
# On a file, $JOURNAL_STREAM still set: a start-up refusal is a plain line in the file.
sh -c 'export JOURNAL_STREAM=$(stat -L -c %d:%i /proc/self/fd/2); exec "$@" 2>"$0"' "$tmp/file.log" \
  "$bin/sprayd" --sim --no-rt --socket "$tmp/no/such/dir/s.sock" --db "$tmp/h2.db" \
  </dev/null >/dev/null
sleep 0.3
journalctl -D /run/log/journal -o json --no-pager >"$tmp/journal.json"
kill "$jpid"; wait "$jpid" 2>/dev/null
exit 0
INNER
timeout 60 unshare -m --propagation private bash "$tmp/inner.sh" "$bin" "$tmp" "$journald" \
  || { echo "the run in the private namespace failed"; exit 1; }

fail=0
# Every one of the patterns on one entry of sprayd's.
entry() {
  local lines
  lines=$(grep -F '"SYSLOG_IDENTIFIER":"sprayd"' "$tmp/journal.json" | grep -F '"_TRANSPORT":"journal"')
  for p in "$@"; do lines=$(grep -F -- "$p" <<<"$lines"); done
  [ -n "$lines" ] || { echo "no native journal entry with: $*"; fail=1; }
}
entry '"SPRAYD_EVENT":"startup"' '"SPRAYD_BACKEND":"sim"' '"SPRAYD_MODE":"off"' '"PRIORITY":"6"' \
  '"MESSAGE":"sprayd ' 'plant SIMULATOR'
entry '"SPRAYD_EVENT":"mode"' '"SPRAYD_MODE":"pressure"' '"SPRAYD_ACTOR":"root"'
entry '"SPRAYD_EVENT":"alarm"' '"SPRAYD_ALARM":"pressure_out_of_range"' '"SPRAYD_ALARM_STATE":"raised"' \
  '"PRIORITY":"4"'
entry '"SPRAYD_EVENT":"stop"' '"MESSAGE":"stopped: valve holding, sections closed"'
# Nothing of sprayd's went to the stream as a "<N>" line instead.
if grep -F '"_TRANSPORT":"stdout"' "$tmp/journal.json" | grep -F '"SYSLOG_IDENTIFIER":"sprayd-stream"' \
    | grep -F '"MESSAGE":' >/dev/null; then
  echo "sprayd wrote lines to the journal's stream instead of native entries:"
  grep -F '"SYSLOG_IDENTIFIER":"sprayd-stream"' "$tmp/journal.json" | head -3
  fail=1
fi
grep -q '^sprayd: error: .*no/such/dir' "$tmp/file.log" \
  || { echo "stderr to a file, \$JOURNAL_STREAM set: not a plain line:"; cat "$tmp/file.log"; fail=1; }
if grep -F 'no/such/dir' "$tmp/journal.json" >/dev/null; then
  echo "the refusal written to a file went to the journal too"; fail=1
fi
n=$(grep -cF '"SYSLOG_IDENTIFIER":"sprayd"' "$tmp/journal.json")
[ "$fail" -eq 0 ] && echo "journal: $n native entries of sprayd's with their fields; a file gets plain lines"
exit "$fail"

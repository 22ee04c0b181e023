#!/usr/bin/env bash
# Runs README.md's "A first session" block as a user pasting it would, from the source tree,
# with the programs of the build it is given in place of build/bin. Every line must succeed but
# the one the README says is refused (gains E=7); sprayd must be gone at the end, its socket
# removed, and the export written to the temporary directory.
set -uo pipefail
src=$1 bin=$2
block=$(awk '/^### A first session/{f=1; next} f && /^```sh/{g=1; next} g && /^```/{exit} g' "$src/README.md")
[ -n "$block" ] || { echo "no first-session block in README.md"; exit 1; }
block=${block//build\/bin\//$bin/}
failures=$(mktemp); out=$(mktemp)
trap 'rm -f "$failures" "$out"' EXIT
cd "$src"
# The block, with a trap that notes each command that fails; `d` is printed for the checks.
timeout 120 bash -c "trap 'echo \"\$BASH_COMMAND\" >>$failures' ERR
$block
echo \"dir=\$d\"" >"$out" 2>&1
rc=$?
d=$(sed -n 's/^dir=//p' "$out")
fail=0
expected="$bin/sprayctl gains E=7"
while IFS= read -r line; do
  [ "$line" = "$expected" ] && continue
  echo "failed: $line"; fail=1
done <"$failures"
grep -qxF "$expected" "$failures" || { echo "gains E=7 was not refused"; fail=1; }
[ "$rc" -eq 0 ] || { echo "the block ended with status $rc"; fail=1; }
[ -n "$d" ] && [ -s "$d/run.csv" ] || { echo "no export in the temporary directory ($d)"; fail=1; }
[ -e "$d/sprayd.sock" ] && { echo "the socket is still there after kill %1"; fail=1; }
[ "$fail" -eq 0 ] || { cat "$out"; exit 1; }
echo "README first session: every line ran; gains E=7 refused; $(wc -l <"$d/run.csv") lines in run.csv"
rm -rf "$d"

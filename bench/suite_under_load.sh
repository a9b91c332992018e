#!/bin/bash
# The suite under load (issue 31): N `make test` runs on one fresh clone of this checkout's HEAD, each with
# two busy loops (`yes > /dev/null`) beside it. Every test's outcome is printed (-v) into OUT/runI.log; a run
# still going after 30 min is dumped (py-spy, when installed) into OUT/hangI.txt and killed.
#   bench/suite_under_load.sh [N=5] [OUT=/tmp/pacman-suite-under-load]
set -u
repo=$(git rev-parse --show-toplevel); n=${1:-5}; out=${2:-/tmp/pacman-suite-under-load}
rm -rf "$out" && mkdir -p "$out" && git clone -q "$repo" "$out/main"
cd "$out/main"
echo "== setup $(date -Is) $(git log --oneline -1)"
make setup > "$out/setup.log" 2>&1 || { echo "setup failed"; tail -20 "$out/setup.log"; exit 1; }
for i in $(seq 1 "$n"); do
  yes > /dev/null & y1=$!; yes > /dev/null & y2=$!
  start=$(date +%s)
  PYTEST_ADDOPTS="-v" setsid make test < /dev/null > "$out/run$i.log" 2>&1 & m=$!
  while kill -0 $m 2>/dev/null && [ $(( $(date +%s) - start )) -lt 1800 ]; do sleep 5; done
  if kill -0 $m 2>/dev/null; then
    echo "== run $i: still running after 1800 s: dumping and killing"
    if command -v py-spy > /dev/null; then
      for p in $(pgrep -f "exec(eval(sys.stdin.readline()))"); do py-spy dump --native --pid "$p"; done > "$out/hang$i.txt" 2>&1
    fi
    kill -- -$m; sleep 5; kill -9 -- -$m 2>/dev/null
  fi
  wait $m; rc=$?
  kill $y1 $y2
  echo "== run $i: rc=$rc $(( $(date +%s) - start )) s; $(grep -E '[0-9]+ (passed|failed)' "$out/run$i.log" | tail -1)"
  grep -E "^FAILED|^ERROR" "$out/run$i.log" | head -20
done

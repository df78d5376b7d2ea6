#!/bin/bash
# Closed loops per second of `rmpc campaign` against one `rmpc simulate`
# process per run, on the same work (campaigns/throughput.toml: 24 runs of
# paper-scaled-cost, 400 steps, Algorithm 1 + 3 fixed modes = 96 closed
# loops), 2 workers each, three interleaved rounds.
# Usage: campaigns/throughput.sh [path/to/rmpc]
set -e
B=${1:-target/ci-test/rmpc}
T=$(mktemp -d)
for i in 1 2 3; do
  rm -rf "$T/sim" "$T/c"
  t0=$(date +%s.%N)
  seq 1 24 | xargs -P 2 -I{} "$B" simulate --seed {} --no-plots -o "$T/sim/{}" --cache "$T/cache" > /dev/null
  t1=$(date +%s.%N)
  "$B" campaign campaigns/throughput.toml --out "$T/c" --cache "$T/cache" --no-plots -j 2 > /dev/null
  t2=$(date +%s.%N)
  echo "round $i: processes $(echo "$t1 - $t0" | bc) s, campaign $(echo "$t2 - $t1" | bc) s"
done
rm -rf "$T"

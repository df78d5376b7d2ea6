#!/usr/bin/env bash
# Per-QP time of our dual active-set solver against the DAQP C solver on the
# QPs of the closed loop of `paper-scaled-cost`, at N = 50 and N = 100.
#
#   bench/daqp/run.sh <path-to-daqp-checkout> [rounds]
#
# Compiles DAQP's C sources (src/*.c of the checkout) and harness.c with
# gcc -O3 -march=native (plus DAQP's default FASTER_MATH flags), builds the
# export_qps example in release for the same instruction set
# (RUSTFLAGS=-C target-cpu=native, in its own target folder
# target/cpu-native), exports the QPs of both horizons, then runs
# the two timings interleaved in this session: for each round, ours and DAQP
# at N = 50, then ours and DAQP at N = 100 (default 3 rounds). Prints every
# round with its ratio ours / DAQP of the per-QP median and p99 (two timings
# next to each other in time see nearly the same load), then the median and
# range over the rounds of every time and ratio.
#
# Environment: RMPC_DAQP_OUT (folder for the binary and the QP files;
# default a new temporary folder), RMPC_DAQP_REPS (replays per timing,
# default 5), RMPC_DAQP_CPU (pin both timings to this CPU with taskset),
# RMPC_DAQP_PRIMAL_TOL (DAQP's primal tolerance; default DAQP's own, 1e-6),
# RMPC_DAQP_HORIZONS (default "50 100"), RMPC_DAQP_ISA ("native", the
# default: both compiled for this machine's CPU; "generic": neither, gcc's
# and rustc's default x86-64 baseline, the Rust build in the ordinary
# target folder), CARGO_TARGET_DIR (overrides the Rust target folder).
set -euo pipefail

daqp=${1:?usage: bench/daqp/run.sh <path-to-daqp-checkout> [rounds]}
rounds=${2:-3}
root=$(cd "$(dirname "$0")/../.." && pwd)
out=${RMPC_DAQP_OUT:-$(mktemp -d)}
reps=${RMPC_DAQP_REPS:-5}
horizons=${RMPC_DAQP_HORIZONS:-"50 100"}
mkdir -p "$out"

if [[ ! -f "$daqp/include/api.h" || ! -f "$daqp/src/daqp.c" ]]; then
    echo "run.sh: $daqp is not a DAQP checkout (no include/api.h, src/daqp.c)" >&2
    exit 2
fi

pin=()
if [[ -n "${RMPC_DAQP_CPU:-}" ]]; then
    pin=(taskset -c "$RMPC_DAQP_CPU")
fi
daqp_opts=(--reps "$reps")
if [[ -n "${RMPC_DAQP_PRIMAL_TOL:-}" ]]; then
    daqp_opts+=(--primal-tol "$RMPC_DAQP_PRIMAL_TOL")
fi

isa=${RMPC_DAQP_ISA:-native}
cflags=(-O3 -fassociative-math -fno-signed-zeros -fno-trapping-math)
target=${CARGO_TARGET_DIR:-$root/target}
case "$isa" in
    native)
        cflags+=(-march=native)
        export RUSTFLAGS="${RUSTFLAGS:-} -C target-cpu=native"
        target=${CARGO_TARGET_DIR:-$root/target/cpu-native}
        ;;
    generic) ;;
    *)
        echo "run.sh: RMPC_DAQP_ISA must be native or generic" >&2
        exit 2
        ;;
esac
echo "== gcc ${cflags[*]} (DAQP $(git -C "$daqp" rev-parse HEAD 2>/dev/null || echo 'commit unknown'))"
gcc "${cflags[@]}" -I"$daqp/include" "$root/bench/daqp/harness.c" "$daqp"/src/*.c -lm \
    -o "$out/harness"

echo "== RUSTFLAGS='${RUSTFLAGS:-}' cargo build --release -p anytime-rmpc-sim --example export_qps (in $target)"
(cd "$root" && CARGO_TARGET_DIR="$target" cargo build --release -q -p anytime-rmpc-sim --example export_qps)
ex="$target/release/examples/export_qps"

for n in $horizons; do
    "$ex" export --horizon "$n" --out "$out/qps-N$n.bin"
done

# field NAME LINE: the value of NAME=... in a RESULT line.
field() { sed -n "s/.* $1=\([^ ]*\).*/\1/p" <<<"$2"; }

declare -A med p99 rmed rp99
for ((r = 1; r <= rounds; r++)); do
    for n in $horizons; do
        ours=$("${pin[@]}" "$ex" time "$out/qps-N$n.bin" --reps "$reps" 2>/dev/null | grep 'set=step')
        them=$("${pin[@]}" "$out/harness" "$out/qps-N$n.bin" "${daqp_opts[@]}" 2>/dev/null)
        agree=$(grep '^AGREE' <<<"$them")
        them=$(grep 'set=step' <<<"$them")
        om=$(field median_us "$ours") op=$(field p99_us "$ours")
        dm=$(field median_us "$them") dp=$(field p99_us "$them")
        q=$(awk -v a="$om" -v b="$dm" 'BEGIN {printf "%.4f", a / b}')
        q99=$(awk -v a="$op" -v b="$dp" 'BEGIN {printf "%.4f", a / b}')
        printf 'round %d N=%-3s ours: median %8s us  p99 %8s us | DAQP: median %8s us  p99 %8s us (update %s us) | ratio %s, p99 %s\n' \
            "$r" "$n" "$om" "$op" "$dm" "$dp" "$(field update_median_us "$them")" "$q" "$q99"
        [[ $r -eq 1 ]] && echo "        $agree"
        med[ours,$n]+="$om " med[daqp,$n]+="$dm " p99[ours,$n]+="$op " p99[daqp,$n]+="$dp "
        rmed[$n]+="$q " rp99[$n]+="$q99 "
    done
done

# stats LIST: "median (min..max)" of the numbers in LIST.
stats() {
    tr ' ' '\n' <<<"$1" | grep . | sort -g |
        awk '{v[NR]=$1} END {printf "%s (%s..%s)", v[int((NR+1)/2)], v[1], v[NR]}'
}
echo "== step QPs: per-QP time = median of $reps replays; median (min..max) over $rounds rounds"
for n in $horizons; do
    echo "N=$n  ours median $(stats "${med[ours,$n]}") us, p99 $(stats "${p99[ours,$n]}") us"
    echo "       DAQP median $(stats "${med[daqp,$n]}") us, p99 $(stats "${p99[daqp,$n]}") us"
    echo "       ratio ours/DAQP (per round): median $(stats "${rmed[$n]}"), p99 $(stats "${rp99[$n]}")"
done

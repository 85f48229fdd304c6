#!/usr/bin/env bash
# Cross-checks the SysTick instruction count of `bench` with an instruction
# trace: QEMU runs one instruction per block (-singlestep) and logs every
# block it executes (-d exec,nochain), so the lines from the entry of
# `bench::predict` to the return of the predictor's `predict` count the
# instructions of one call exactly, without any measurement overhead.
#
#   bash firmware-example/scripts/trace_count.sh   # after `cargo build --release`
#
# Needs binutils-arm-none-eabi. Takes about a minute (the trace, a few
# million lines, is streamed through a pipe, never stored).
set -euo pipefail
cd "$(dirname "$0")/.."
elf=${CARGO_TARGET_DIR:-target}/thumbv7em-none-eabihf/release/bench
[ -f "$elf" ] || { echo "trace_count: build first (cargo build --release)"; exit 1; }

entry=$(arm-none-eabi-nm "$elf" | awk '$3 ~ /5bench7predict/ { print $1 }')
[ -n "$entry" ] || { echo "trace_count: no bench::predict in $elf"; exit 1; }
# bench::predict may tail-call the predictor's predict (b.w); its returns are
# then the `pop {..., pc}` / `bx lr` of that function.
body=$(arm-none-eabi-objdump -d "$elf" --start-address=0x$entry --stop-address=$(printf '0x%x' $((0x$entry + 64))))
callee=$(echo "$body" | awk '$4 == "b.w" { print $5; exit }')
fn=${callee:-$entry}
size=$(arm-none-eabi-nm -S "$elf" | awk -v a="$(printf '%08x' $((0x$fn)))" '$1 == a { print $2 }')
rets=$(arm-none-eabi-objdump -d "$elf" --start-address=0x$fn --stop-address=$(printf '0x%x' $((0x$fn + 0x$size))) |
    awk '/pop[ \t].*pc|bx[ \t]+lr/ { sub(":", "", $1); printf "%s ", $1 }')
echo "trace_count: bench::predict at 0x$entry, returns of 0x$fn at: $rets"

fifo=$(mktemp -u)
mkfifo "$fifo"
trap 'rm -f "$fifo"' EXIT
(
    awk -v entry="$(printf '%08x' $((0x$entry)))" -v rets="$rets" '
        BEGIN { n = split(rets, r, " "); for (i = 1; i <= n; i++) { x = r[i]; while (length(x) < 8) x = "0" x; ret[x] = 1 } }
        { split($4, a, "/"); pc = a[2] }
        pc == entry { start = NR; calls++ }
        start && (pc in ret) {
            k = NR - start + 1; start = 0
            if (calls == 1) printf "trace_count: first call of predict (12 %% moisture): %d instructions\n", k
            hist[k]++; if (k > max) max = k; if (min == "" || k < min) min = k
        }
        END {
            printf "trace_count: %d calls of predict (all moistures and modes of the bench): min %d, max %d instructions\n", calls, min, max
            printf "FIGURE instructions_predict_trace_max %d instructions\n", max
            for (k in hist) printf "trace_count:   %d instructions: %d calls\n", k, hist[k]
        }
    ' "$fifo"
) &
timeout 120 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic \
    -semihosting-config enable=on,target=native -icount shift=8 -singlestep \
    -d exec,nochain -D "$fifo" -kernel "$elf" </dev/null |
    awk '$2 == "instructions_predict_12pct" { print "trace_count: (the SysTick figure at 12 % reads " $3 " under -singlestep)" }'
wait

#!/usr/bin/env bash
# Builds the spreader-controller firmware (firmware-example/) for the
# Cortex-M4F, runs its control logic's unit tests on the host, boots it in
# QEMU's mps2-an386 machine, and checks that the predictions it prints equal
# the host predictor's to 1e-5 (relative). Builds the C example
# (firmware-example/c/, arm-none-eabi-gcc against the predictor's C ABI),
# boots it and checks its predictions equal the Rust firmware's to 1e-6.
# Then prints the benchmark figures
# (instruction count under -icount, flash/RAM added by the predictor, stack
# by painting) and fails if one misses its target of issue 4
# (FIRMWARE_STRICT_TARGETS=0: report only); see firmware-example/README.md.
#
#   bash scripts/firmware.sh            # everything
#   bash scripts/firmware.sh --figures  # only the benchmark figures
#
# A missing cross target or QEMU is reported with a loud SKIPPED line and
# exit 0 (scripts/setup.sh installs both); anything else that fails, a
# firmware that panics, hangs or prints different numbers, exits non-zero.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
FW="$ROOT/firmware-example"
TARGET=thumbv7em-none-eabihf
RTOL=1e-5
only_figures=0
[ "${1:-}" = "--figures" ] && only_figures=1

skip() {
    echo "############ SKIPPED: firmware: $* ############"
    exit 0
}

if ! command -v rustup >/dev/null 2>&1; then
    skip "no rustup, cannot add the $TARGET target"
fi
if ! rustup target add "$TARGET" >/dev/null 2>&1; then
    skip "rustup target add $TARGET failed"
fi
if ! command -v qemu-system-arm >/dev/null 2>&1; then
    skip "qemu-system-arm not found (apt-get install -y qemu-system-arm)"
fi

HOST=$(rustc -vV | sed -n 's/^host: //p')
FW_TARGET_DIR=${CARGO_TARGET_DIR:-$FW/target}
ELF_DIR="$FW_TARGET_DIR/$TARGET/release"
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT

qemu() { # qemu ELF [extra qemu args...]; prints the semihosting output
    local elf=$1
    shift
    # stdin from /dev/null: -nographic attaches the monitor to stdio, and
    # QEMU refuses to start on a closed stdin (or stops on a terminal it
    # does not own under `timeout`).
    timeout 60 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic \
        -semihosting-config enable=on,target=native "$@" -kernel "$elf" </dev/null
}

cd "$FW"
echo "== firmware: build for $TARGET (predictor with default features off)"
cargo build --release --bins

if [ $only_figures -eq 0 ]; then
    # The firmware is its own workspace, outside the root's fmt and clippy.
    echo "== firmware: rustfmt and clippy (target and host)"
    cargo fmt --check
    cargo clippy --release --bins -- -D warnings
    cargo clippy --release --lib --tests --examples --target "$HOST" -- -D warnings
    RUSTDOCFLAGS="-D warnings" cargo doc --release --quiet --no-deps --lib --target "$HOST"

    echo "== firmware: control-logic unit tests on the host ($HOST)"
    cargo test --release --lib --target "$HOST"

    echo "== firmware: boot in QEMU mps2-an386"
    set +e
    qemu "$ELF_DIR/spreader-firmware" >"$WORK/firmware.txt" 2>&1
    rc=$?
    set -e
    cat "$WORK/firmware.txt"
    if [ $rc -ne 0 ]; then
        echo "firmware: FAIL: QEMU exited with status $rc (124 = timed out after 60 s)"
        exit 1
    fi
    if ! grep -q '^FIRMWARE OK$' "$WORK/firmware.txt"; then
        echo "firmware: FAIL: the firmware did not print its closing 'FIRMWARE OK' line"
        exit 1
    fi

    echo "== firmware: a panic must exit QEMU non-zero (panic-check)"
    set +e
    qemu "$ELF_DIR/panic-check" >"$WORK/panic.txt" 2>&1
    rc=$?
    set -e
    cat "$WORK/panic.txt"
    if [ $rc -eq 0 ] || [ $rc -eq 124 ] || ! grep -q 'panicked at' "$WORK/panic.txt"; then
        echo "firmware: FAIL: a panic gave QEMU status $rc (want non-zero, not the 124 of a hang) and no panic message"
        exit 1
    fi

    echo "== firmware: a HardFault must exit QEMU non-zero (hardfault-check)"
    set +e
    qemu "$ELF_DIR/hardfault-check" >"$WORK/fault.txt" 2>&1
    rc=$?
    set -e
    cat "$WORK/fault.txt"
    if [ $rc -eq 0 ] || [ $rc -eq 124 ] || ! grep -q '^HARDFAULT' "$WORK/fault.txt"; then
        echo "firmware: FAIL: a HardFault gave QEMU status $rc (want non-zero, not the 124 of a hang) and no HARDFAULT line"
        exit 1
    fi

    echo "== firmware: host reference (the predictor crate on $HOST)"
    cargo run --release --quiet --example host_reference --target "$HOST" >"$WORK/host.txt"
    echo "== firmware: compare firmware and host predictions (rtol $RTOL)"
    awk -v rtol="$RTOL" -f "$FW/scripts/compare.awk" "$WORK/firmware.txt" "$WORK/host.txt"

    # The same numbers from the user-facing host tool, `fertibond predict
    # --json`, for every successful built-in prediction of the sweep.
    echo "== firmware: compare firmware and \`fertibond predict --json\` (rtol $RTOL)"
    (cd "$ROOT" && cargo build --release --quiet -p fertibond --bin fertibond)
    cli="${CARGO_TARGET_DIR:-$ROOT/target}/release/fertibond"
    grep '^PRED set=builtin ' "$WORK/firmware.txt" | grep -v ' error=' >"$WORK/fw-builtin.txt" || true
    : >"$WORK/cli.txt"
    while read -r _ _ mode_kv m_kv _; do
        mode=${mode_kv#mode=}
        m=${m_kv#moisture_pct=}
        case $mode in
        min-distance) cli_mode=minimum-distance ;;
        table9) cli_mode=table9 ;;
        *) echo "firmware: FAIL: unknown mode $mode"; exit 1 ;;
        esac
        "$cli" predict --moisture "$m" --mode "$cli_mode" --entry-radius-m 0.1 --safety-factor 1.5 --json \
            | awk -v set=builtin -v mode="$mode" -v moisture="$m" -f "$FW/scripts/cli2pred.awk" >>"$WORK/cli.txt"
    done <"$WORK/fw-builtin.txt"
    awk -v rtol="$RTOL" -f "$FW/scripts/compare.awk" "$WORK/fw-builtin.txt" "$WORK/cli.txt"

    # The firmware's prediction bounds against the CLI's (`bounds` in its JSON).
    echo "== firmware: compare firmware bounds and \`fertibond predict --json\` bounds (rtol $RTOL)"
    grep '^BOUNDS set=builtin ' "$WORK/firmware.txt" | grep -v ' error=' >"$WORK/fw-bounds.txt" || true
    : >"$WORK/cli-bounds.txt"
    while read -r _ _ mode_kv conf_kv m_kv _; do
        m=${m_kv#moisture_pct=}
        conf=$(awk -v c="${conf_kv#confidence=}" 'BEGIN { printf "%g", c }')
        "$cli" predict --moisture "$m" --entry-radius-m 0.1 --safety-factor 1.5 --confidence "$conf" --json \
            | awk -v kind=bounds -v set=builtin -v mode="${mode_kv#mode=}" -v moisture="$m" -f "$FW/scripts/cli2pred.awk" >>"$WORK/cli-bounds.txt"
    done <"$WORK/fw-bounds.txt"
    awk -v rtol="$RTOL" -f "$FW/scripts/compare.awk" "$WORK/fw-bounds.txt" "$WORK/cli-bounds.txt"
fi

# The C example: a C firmware linked against the predictor's C ABI
# (predictor/ffi, built here as a staticlib for the target).
C_RTOL=1e-6
c_ok=0
if command -v arm-none-eabi-gcc >/dev/null 2>&1; then
    echo "== firmware: the C ABI as a staticlib for $TARGET, and the C example (arm-none-eabi-gcc)"
    (cd "$ROOT" && cargo rustc --quiet -p fertibond-predictor-ffi --target "$TARGET" \
        --profile firmware --crate-type staticlib)
    ffi_lib="${CARGO_TARGET_DIR:-$ROOT/target}/$TARGET/firmware/libfertibond_predictor_ffi.a"
    bash "$FW/c/build.sh" "$ffi_lib" "$WORK/c"
    set +e
    qemu "$WORK/c/c-demo" >"$WORK/c-demo.txt" 2>&1
    rc=$?
    set -e
    grep -v '^PRED \|^BOUNDS ' "$WORK/c-demo.txt" || true
    if [ $rc -ne 0 ] || ! grep -q '^C EXAMPLE OK$' "$WORK/c-demo.txt"; then
        echo "firmware: FAIL: the C example exited with status $rc (124 = timed out) or failed a check"
        exit 1
    fi
    if arm-none-eabi-nm -C "$WORK/c/c-demo" | grep -q 'core::panicking'; then
        echo "firmware: FAIL: the C example links a Rust panic path"
        exit 1
    fi
    c_ok=1
    if [ $only_figures -eq 0 ]; then
        echo "== firmware: compare the C example's predictions with the Rust firmware's (rtol $C_RTOL)"
        awk '$1 == "PRED" || $1 == "BOUNDS"' "$WORK/c-demo.txt" | awk -f "$FW/c/exact2dec.awk" >"$WORK/c-lines.txt"
        awk '($1 == "PRED" || $1 == "BOUNDS") && $2 == "set=builtin" && !/ error=/ { print; next }
             $1 == "PRED" && $2 == "set=blob-paper" && $3 == "mode=min-distance" && !/ error=/' \
            "$WORK/firmware.txt" >"$WORK/rust-lines.txt"
        awk -v rtol="$C_RTOL" -f "$FW/scripts/compare.awk" "$WORK/rust-lines.txt" "$WORK/c-lines.txt"
    fi
else
    echo "############ SKIPPED: arm-none-eabi-gcc not found (apt-get install -y gcc-arm-none-eabi): no C example ############"
fi

echo "== firmware: benchmark figures (QEMU -icount shift=8; arm-none-eabi-size)"
set +e
qemu "$ELF_DIR/bench" -icount shift=8 >"$WORK/bench.txt" 2>&1
rc=$?
set -e
cat "$WORK/bench.txt"
if [ $rc -ne 0 ] || ! grep -q '^BENCH OK$' "$WORK/bench.txt"; then
    echo "firmware: FAIL: the bench firmware exited with status $rc"
    exit 1
fi
if command -v arm-none-eabi-size >/dev/null 2>&1; then
    bash "$FW/scripts/footprint.sh" "$ELF_DIR" | tee -a "$WORK/bench.txt"
    if [ $c_ok -eq 1 ]; then
        # The C example's figures, measured like the Rust ones: probe minus
        # the same C shell without the library; its stack by painting.
        bash "$FW/scripts/footprint.sh" --c "$WORK/c" | tee -a "$WORK/bench.txt"
        grep '^FIGURE c_stack_' "$WORK/c-demo.txt" | tee -a "$WORK/bench.txt"
    fi
    # The exact count from an instruction trace (the SysTick figures above
    # include a few dozen instructions of measurement wrapper).
    bash "$FW/scripts/trace_count.sh" | tee -a "$WORK/bench.txt" \
        || echo "############ WARNING: trace_count.sh failed: no exact trace count ############"
else
    echo "############ SKIPPED: arm-none-eabi-size not found (apt-get install -y binutils-arm-none-eabi): no flash/RAM figures ############"
fi

# The whole demo's stack, painted by the firmware itself (booted here too
# with --figures).
if [ ! -s "$WORK/firmware.txt" ]; then
    qemu "$ELF_DIR/spreader-firmware" >"$WORK/firmware.txt" 2>&1 || true
fi
demo_stack=$(sed -n 's/^INFO demo_stack_max_bytes=Some(\([0-9]*\))$/\1/p' "$WORK/firmware.txt")
if [ -n "$demo_stack" ]; then
    echo "FIGURE stack_demo_max $demo_stack bytes" | tee -a "$WORK/bench.txt"
fi

# The targets of issue 4. Every one is met (firmware-example/README.md), so
# missing one fails the run; FIRMWARE_STRICT_TARGETS=0 only reports it (to
# see all figures of an experiment that breaks one).
echo "== firmware: figures against their targets"
over=0
target() { # target NAME LIMIT UNIT
    local v
    v=$(awk -v n="$1" '$1 == "FIGURE" && $2 == n { print $3 }' "$WORK/bench.txt")
    if [ -z "$v" ]; then
        printf '  %-36s %10s  (target <= %s %s)  NOT MEASURED\n' "$1" "-" "$2" "$3"
        over=1
    elif [ "$v" -le "$2" ]; then
        printf '  %-36s %10s  (target <= %s %s)  ok\n' "$1" "$v" "$2" "$3"
    else
        printf '  %-36s %10s  (target <= %s %s)  ######## OVER TARGET ########\n' "$1" "$v" "$2" "$3"
        over=1
    fi
}
target instructions_predict_max 5000 instructions
target instructions_predict_trace_max 5000 instructions
target instructions_controller_step_max 5000 instructions
# Issue 18: the prediction bounds and the controller on the lower bound.
target instructions_predict_bounds_max 5000 instructions
target instructions_controller_step_lower_bound_max 5000 instructions
target flash_text_added_chain 16384 bytes
# The blob path held issue 4's 16 KiB with format-1 blobs; decoding and
# compiling format 2's prediction intervals measure about +3.6 KB more
# (firmware-example/README.md). 20 KiB until the decoder is slimmed.
target flash_text_added_blob 20480 bytes
target static_ram_added_chain 0 bytes
target heap_bytes 0 bytes
target stack_predict_max 2048 bytes
target stack_predict_bounds_max 2048 bytes
target stack_controller_step_max 2048 bytes
target stack_controller_step_lower_bound_max 2048 bytes
target stack_blob_update 2048 bytes
target stack_controller_start 2048 bytes
target stack_demo_max 2048 bytes
if [ $over -ne 0 ]; then
    if [ "${FIRMWARE_STRICT_TARGETS:-1}" = "0" ]; then
        echo "############ WARNING: a figure misses its target (not failing: FIRMWARE_STRICT_TARGETS=0) ############"
    else
        echo "firmware: FAIL: a figure misses its target (FIRMWARE_STRICT_TARGETS=0 only reports it)"
        exit 1
    fi
fi
echo "== firmware: all checks passed"

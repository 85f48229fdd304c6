#!/usr/bin/env bash
# fertibond's test command (the README's second command): sets up a fresh
# machine, runs the whole host test suite, builds the predictor for the
# Cortex-M4F target and runs the firmware under QEMU.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh

echo "== host test suite"
cargo test --workspace --release

echo "== predictor for thumbv7em-none-eabihf (no_std proof)"
if rustup target list --installed 2>/dev/null | grep -q thumbv7em-none-eabihf; then
    cargo build -p fertibond-predictor --no-default-features --target thumbv7em-none-eabihf --release
else
    echo "############ SKIPPED: thumbv7em-none-eabihf target not installed ############"
fi

if [ -f scripts/firmware.sh ]; then
    echo "== firmware under QEMU"
    bash scripts/firmware.sh
fi

echo "== regeneration, quick resolution (the main job), the validation suite on its output, and the drift check against the committed and built-in simulation set"
rm -rf target/regen-quick
start_regen=$(date +%s)
./target/release/fertibond regenerate --quick --out target/regen-quick --quiet
echo "regenerate --quick took $(( $(date +%s) - start_regen )) s"
FERTIBOND_REGEN_DIR=target/regen-quick cargo test --release -p fertibond-validation --test regen_quick -- --ignored

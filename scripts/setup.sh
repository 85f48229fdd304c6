#!/usr/bin/env bash
# Installs what fertibond's tests need on a fresh Debian machine. Idempotent.
# Anything that cannot be installed is reported loudly and skipped; the steps
# that need it then print SKIPPED instead of failing.
set -uo pipefail

need_apt=()
command -v qemu-system-arm >/dev/null 2>&1 || need_apt+=(qemu-system-arm)
command -v arm-none-eabi-size >/dev/null 2>&1 || need_apt+=(binutils-arm-none-eabi)
command -v arm-none-eabi-gcc >/dev/null 2>&1 || need_apt+=(gcc-arm-none-eabi)   # the C example of the C ABI
command -v rsvg-convert >/dev/null 2>&1 || need_apt+=(librsvg2-bin)   # optional: PNG copies of figures
if [ ${#need_apt[@]} -gt 0 ]; then
    if command -v apt-get >/dev/null 2>&1; then
        SUDO=""
        [ "$(id -u)" -ne 0 ] && command -v sudo >/dev/null 2>&1 && SUDO="sudo"
        echo "setup: installing ${need_apt[*]}"
        $SUDO apt-get update -qq || echo "setup: WARNING: apt-get update failed"
        for pkg in "${need_apt[@]}"; do
            DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "$pkg" >/dev/null \
                || echo "setup: WARNING: could not install $pkg; the checks that need it will be SKIPPED"
        done
    else
        echo "setup: WARNING: no apt-get; ${need_apt[*]} missing; the checks that need them will be SKIPPED"
    fi
fi

if command -v rustup >/dev/null 2>&1; then
    rustup component add rustfmt clippy >/dev/null 2>&1 || echo "setup: WARNING: could not add rustfmt/clippy"
    rustup target add thumbv7em-none-eabihf >/dev/null 2>&1 \
        || echo "setup: ############ SKIPPED: rustup target add thumbv7em-none-eabihf failed; cross builds will be skipped ############"
else
    echo "setup: ############ SKIPPED: no rustup; cross builds will be skipped ############"
fi
exit 0

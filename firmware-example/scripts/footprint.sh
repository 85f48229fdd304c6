#!/usr/bin/env bash
# Flash and RAM added by the predictor, from arm-none-eabi-size on the
# footprint probes (src/bin/footprint_*.rs): each figure is a probe minus
# footprint-base, the same firmware shell without the predictor. Also checks
# that no allocator is linked (zero heap) and says whether any panic path
# survived into the probes.
#
#   bash firmware-example/scripts/footprint.sh firmware-example/target/thumbv7em-none-eabihf/release
#   bash firmware-example/scripts/footprint.sh --c DIR   # the C example's probes (c/build.sh)
set -euo pipefail

section() { # section ELF NAME -> bytes (0 if absent)
    arm-none-eabi-size -A "$1" | awk -v s="$2" '$1 == s { n = $2 } END { print n + 0 }'
}

if [ "${1:-}" = "--c" ]; then
    # The C ABI in a C firmware: c-footprint-chain (fb_init, fb_load_builtin,
    # fb_predict, fb_conservative_disc_limit_rpm) and c-footprint-blob (+
    # fb_load_blob and the blob bytes) minus c-footprint-base (the same C
    # shell without the library).
    dir=${2:?usage: footprint.sh --c DIR}
    base="$dir/c-footprint-base"
    for probe in chain blob; do
        elf="$dir/c-footprint-$probe"
        echo "FIGURE c_flash_text_added_$probe $(( $(section "$elf" .text) - $(section "$base" .text) )) bytes"
        echo "FIGURE c_flash_rodata_added_$probe $(( $(section "$elf" .rodata) - $(section "$base" .rodata) )) bytes"
        echo "FIGURE c_static_ram_added_$probe $(( $(section "$elf" .data) + $(section "$elf" .bss) - $(section "$base" .data) - $(section "$base" .bss) )) bytes (the caller's FbPredictor and FbScratch)"
    done
    exit 0
fi
dir=${1:?usage: footprint.sh ELF_DIR}

for probe in footprint-base footprint-chain footprint-blob; do
    [ -f "$dir/$probe" ] || { echo "footprint: FAIL: $dir/$probe not built"; exit 1; }
done

base_text=$(section "$dir/footprint-base" .text)
base_rodata=$(section "$dir/footprint-base" .rodata)
base_ram=$(( $(section "$dir/footprint-base" .data) + $(section "$dir/footprint-base" .bss) ))
for probe in footprint-chain footprint-blob; do
    elf="$dir/$probe"
    text=$(( $(section "$elf" .text) - base_text ))
    rodata=$(( $(section "$elf" .rodata) - base_rodata ))
    ram=$(( $(section "$elf" .data) + $(section "$elf" .bss) - base_ram ))
    name=${probe#footprint-}
    echo "FIGURE flash_text_added_${name} $text bytes"
    echo "FIGURE flash_rodata_added_${name} $rodata bytes"
    echo "FIGURE static_ram_added_${name} $ram bytes"
done

# The code one evaluation runs: `evaluate` in footprint-chain and all it
# calls (the rest of the chain's .text is Predictor::new compiling the f64
# set, and the set's assembly, which run once at start-up).
chain="$dir/footprint-chain"
read -r call_bytes call_fns < <(awk -v root='footprint_chain8evaluate' -f "$(dirname "$0")/reachable.awk" \
    <(arm-none-eabi-nm -S "$chain") <(arm-none-eabi-objdump -d "$chain"))
echo "FIGURE flash_text_predict_call $call_bytes bytes ($call_fns functions reachable from one predict)"

heap=0
for elf in "$dir/footprint-base" "$dir/footprint-chain" "$dir/footprint-blob" "$dir/spreader-firmware" "$dir/bench"; do
    if arm-none-eabi-nm "$elf" | grep -Eq '__rust_alloc|__rg_alloc|__rust_alloc_error_handler'; then
        echo "footprint: FAIL: $(basename "$elf") links an allocator"
        heap=1
    fi
done
[ $heap -eq 0 ] && echo "FIGURE heap_bytes 0 bytes (no allocator symbol in any firmware ELF)"
for probe in footprint-chain footprint-blob; do
    if arm-none-eabi-nm "$dir/$probe" | grep -q 'rust_begin_unwind'; then
        echo "INFO $probe keeps a panic path (rust_begin_unwind is linked)"
    else
        echo "INFO $probe has no panic path (no rust_begin_unwind: the predictor's panics were all optimised out)"
    fi
done
exit $heap

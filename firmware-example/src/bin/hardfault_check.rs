//! Proves the fault path: this firmware reads an unmapped address on
//! purpose (QEMU's mps2-an386 raises a BusFault, escalated to HardFault), and
//! `scripts/firmware.sh` requires the HardFault handler in `board.rs` to
//! print the stacked frame and exit QEMU non-zero instead of hanging.
#![no_std]
#![no_main]

#[path = "../board.rs"]
mod board;

use panic_semihosting as _;

/// Nothing is mapped here on mps2-an386 (QEMU `hw/arm/mps2.c`).
const UNMAPPED: usize = 0x6000_0000;

#[cortex_m_rt::entry]
fn main() -> ! {
    // SAFETY: deliberately invalid; the read faults before any value is used.
    let v = unsafe { core::ptr::read_volatile(core::hint::black_box(UNMAPPED) as *const u32) };
    board::exit(v == 0xDEAD_BEEF)
}

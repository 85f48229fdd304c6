#![no_std]
#![no_main]
use cortex_m::peripheral::{syst::SystClkSource, SYST};
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use panic_semihosting as _;

fn ticks<F: FnOnce()>(f: F) -> u32 {
    let a = SYST::get_current();
    f();
    let b = SYST::get_current();
    a.wrapping_sub(b) & 0x00FF_FFFF
}

#[entry]
fn main() -> ! {
    let mut cp = cortex_m::Peripherals::take().unwrap();
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(0x00FF_FFFF);
    cp.SYST.clear_current();
    cp.SYST.enable_counter();
    for _ in 0..3 {
        let e = ticks(|| ());
        let a = ticks(|| cortex_m::asm::delay(core::hint::black_box(10_000)));
        let b = ticks(|| cortex_m::asm::delay(core::hint::black_box(20_000)));
        hprintln!("empty {} a {} b {} per-insn {}", e, a, b, (b - a) as f32 / 20000.0);
    }
    debug::exit(debug::EXIT_SUCCESS);
    loop {}
}

#![no_std]
#![no_main]
#[path = "../board.rs"]
mod board;
use panic_semihosting as _;
#[cortex_m_rt::entry]
fn main() -> ! { board::exit(true) }

//! # spreader-firmware: the control logic of a fertilizer-spreader controller
//!
//! The host-testable half of the firmware example: everything here is
//! `no_std`, allocation-free and safe Rust, runs unchanged on the Cortex-M4F
//! and on the host, and is unit-tested on the host
//! (`cargo test --lib --target <host triple>`; `scripts/firmware.sh` does it).
//! The target-only edge (runtime, semihosting, SysTick, stack painting) is in
//! `src/main.rs`, `src/board.rs` and `src/bin/`.
//!
//! - [`sensor`]: the moisture-sensor trait, a scripted sensor, and the
//!   plausibility monitor (NaN/∞, out of range, stuck value; recovery
//!   hysteresis).
//! - [`control`]: the [`control::Controller`]: reading → predictor
//!   (`fertibond-predictor`: moisture → maximum load → bonding parameters →
//!   Hertz impact speed → disc-speed limit) → disc-drive command, with the
//!   safe fallback speed and fault flag, and coefficient-blob updates that
//!   keep the active set when a blob is rejected.
//! - [`demo`]: the scenario the firmware runs under QEMU and the host
//!   reference runs on the host, printing identical `PRED`/`CTRL`/`BLOB`
//!   lines for `scripts/firmware.sh` to compare.
#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod control;
pub mod demo;
pub mod sensor;

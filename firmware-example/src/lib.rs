//! # spreader-firmware: the host-testable control logic
//!
//! (crate docs to be completed)
#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod sensor;

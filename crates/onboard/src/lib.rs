//! # teachbots-onboard — the robot program, board-independent half
//!
//! The firmware of a teachbots chaser on an 8-bit AVR: the same brain the simulator runs
//! (`teachbots-brain`) and the link protocol's codec (`teachbots-link`, `default-features =
//! false`), with what a real robot adds around them: sensing from ADC counts and tone
//! detectors ([`inputs`]), debounced remote buttons, the Q-tables in EEPROM ([`store`]), the
//! protocol's requests answered ([`robot`]), and the calibrations of the real parts ([`cal`]).
//!
//! Nothing here touches a register: the board modules of the firmware's `teachbots-robot`
//! binary do (`firmware/src/board`). The same code runs on the host too: its own tests (`cargo
//! test -p teachbots-onboard`), and `teachbots-chip`'s `HostChip`, which `teachbots emulate`
//! serves on a pty and processor in the loop holds the AVR image to.
#![cfg_attr(not(test), no_std)]
#![deny(unsafe_code, missing_docs)]

pub mod brains;
pub mod cal;
pub mod inputs;
pub mod ir;
pub mod link;
pub mod pins;
pub mod probe;
pub mod report;
pub mod robot;
pub mod store;
pub mod wheels;

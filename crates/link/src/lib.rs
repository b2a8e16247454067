//! # teachbots-link — the real robot's serial link
//!
//! The paper's chaser took teacher advice over an RF-serial remote, switched between learning
//! and test mode with buttons, and had a button to read its Q-table out. This crate gives that
//! a protocol (`PROTOCOL.md` beside this crate's `Cargo.toml` specifies every byte) and tools:
//!
//! * [`wire`]: the codec, `core` only, no allocation, no panics: what the firmware links.
//!   Build with `default-features = false` for a firmware (`#![no_std]`).
//! * `client` (feature `std`): a host client over any `Read + Write` transport, with timeouts,
//!   retries and sequence numbers; `serial` opens a serial port (no libudev).
//! * `fault` (feature `std`): a fault-injecting transport for tests (smoltcp's
//!   `FaultInjector`).
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(unsafe_code, missing_docs)]

pub mod wire;

#[cfg(feature = "std")]
pub mod client;
#[cfg(feature = "std")]
pub mod fault;
#[cfg(feature = "std")]
pub mod serial;

pub use wire::{
    DecodeError, Encoded, ErrorCode, Frame, Message, PROTOCOL_VERSION, Receiver, RobotInfo,
    StateReport, TableImage, TableSource,
};

//! Processor in the loop: a robot program's ELF on simavr ([`AvrChip`]), one of the
//! [`Chip`]s of `teachbots-chip` (re-exported here). It sits in a simulated world's controller
//! slot ([`ChipController`]) as the host build of the same program ([`HostChip`]) does, and
//! must match it bit for bit; `teachbots-chip`'s docs say what each control step reads and
//! writes.

pub use teachbots_chip::*;

mod avr_chip;
pub use avr_chip::AvrChip;

//! Processor in the loop (the `avr` cargo feature): a robot program's ELF on simavr in the
//! chaser's controller slot of a world (`teachbots_simavr::pil`), its UART on a pty.

use std::path::Path;

#[cfg(feature = "avr")]
use anyhow::Context as _;
use teachbots_chip::{Chip, MemEeprom};

/// `elf` on simavr with this EEPROM, run to its first control step.
#[cfg(feature = "avr")]
pub fn load_chip(elf: &Path, eeprom: &MemEeprom) -> anyhow::Result<Box<dyn Chip>> {
    let chip = teachbots_simavr::pil::AvrChip::load(elf, Some(eeprom))
        .with_context(|| format!("cannot run {} on simavr", elf.display()))?;
    Ok(Box::new(chip))
}

/// Without the `avr` feature: refused, saying how to get it.
#[cfg(not(feature = "avr"))]
pub fn load_chip(elf: &Path, _: &MemEeprom) -> anyhow::Result<Box<dyn Chip>> {
    anyhow::bail!("--firmware {}: {}", elf.display(), crate::emulate::NO_AVR)
}

/// Put `elf` on a simulated chip in robot `index`'s controller slot, its EEPROM holding
/// these tables (as if they had been saved on the robot), or the `eeprom` file's; refused,
/// naming what differs, if the image's sensor model, control step or brain settings are not
/// the world's.
#[cfg(feature = "avr")]
pub fn put_chip(
    world: &mut teachbots_sim::World,
    index: usize,
    elf: &Path,
    avoid: &teachbots_brain::AvoidTable,
    follow: &teachbots_brain::FollowTable,
    eeprom: Option<&Path>,
) -> anyhow::Result<String> {
    let e = crate::emulate::start_eeprom(eeprom, avoid, follow)?;
    crate::emulate::put(world, index, load_chip(elf, &e)?, false)
}

/// The chip's fault, if it has one.
#[cfg(feature = "avr")]
pub fn fault(world: &teachbots_sim::World, index: usize) -> Option<String> {
    world
        .external::<teachbots_chip::ChipController>(index)
        .and_then(|c| c.fault().map(String::from))
}

//! The host build of the chaser's program that fits a world.

use teachbots_brain::ChaserBrain;
use teachbots_onboard::brains::{ChaserTones, TeachChaser, TeachChaserTones};

use crate::{Chip, HostChip, MemEeprom, misfit};

/// The host build of the chaser's program, on this EEPROM, with the settings of `world`: of
/// the four chaser programs `scripts/firmware build` makes (`<board>.elf`, `-teach`,
/// `-tones`, `-teach-tones`), the one whose sensor model, control step and brain settings
/// are the world's. Refused otherwise, naming what differs from the nearest of them.
pub fn host_chip_for(
    world: &teachbots_sim::World,
    eeprom: MemEeprom,
) -> anyhow::Result<Box<dyn Chip>> {
    let chips: [Box<dyn Chip>; 4] = [
        Box::new(HostChip::<ChaserBrain>::new(eeprom.clone())),
        Box::new(HostChip::<TeachChaser>::new(eeprom.clone())),
        Box::new(HostChip::<ChaserTones>::new(eeprom.clone())),
        Box::new(HostChip::<TeachChaserTones>::new(eeprom)),
    ];
    let mut nearest: Option<(Vec<String>, String)> = None;
    for chip in chips {
        let (cfg, step_ms) = chip.settings();
        let diff = misfit(&cfg, step_ms, world.config(), world.step_ms());
        if diff.is_empty() {
            return Ok(chip);
        }
        if nearest.as_ref().is_none_or(|(d, _)| diff.len() < d.len()) {
            nearest = Some((diff, chip.describe()));
        }
    }
    let (diff, what) = nearest.unwrap_or_default();
    anyhow::bail!(
        "scenario `{}` fits none of the chaser's four robot programs (pair or tones, for \
         teaching or not); the nearest, {what}, differs in: {}",
        world.scenario().name,
        diff.join("; ")
    )
}

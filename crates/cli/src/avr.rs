//! Processor in the loop (the `avr` cargo feature): a robot program's ELF on simavr in the
//! chaser's controller slot of a world (`teachbots_simavr::pil`), its UART on a pty.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context as _, bail};
use teachbots_brain::{AvoidTable, FollowTable};
use teachbots_lab::lesson::{Lesson, SimPupil};
use teachbots_lab::teacher::Nobody;
use teachbots_link::emu::SerialRobot;
use teachbots_link::wire::{Receiver, TableImage};
use teachbots_sim::{Controller, World};
use teachbots_simavr::pil::{AvrChip, ChipController, MemEeprom};

/// Put `elf` on a simulated chip in robot `index`'s controller slot, its EEPROM holding
/// these tables (as if they had been saved on the robot); refused, naming what differs, if
/// the image's sensor model, control step or brain settings are not the world's.
pub fn put_chip(
    world: &mut World,
    index: usize,
    elf: &Path,
    avoid: &AvoidTable,
    follow: &FollowTable,
    eeprom: Option<&Path>,
) -> anyhow::Result<String> {
    let e = match eeprom.filter(|p| p.exists()) {
        Some(p) => {
            let bytes = std::fs::read(p)
                .with_context(|| format!("cannot read the EEPROM image {}", p.display()))?;
            let want = usize::from(teachbots_simavr::pil::EEPROM_BYTES);
            if bytes.len() != want {
                bail!(
                    "{}: an EEPROM image of {} bytes, the robot program's is {want}",
                    p.display(),
                    bytes.len()
                );
            }
            MemEeprom(bytes)
        }
        None => MemEeprom::with_tables(&TableImage::of(avoid, follow)),
    };
    let chip = AvrChip::load(elf, Some(&e))
        .with_context(|| format!("cannot run {} on simavr", elf.display()))?;
    // Refused with what differs unless the image runs with the world's sensor model, control
    // step and brain settings.
    let c = ChipController::fitted(Box::new(chip), world)?;
    let what = teachbots_sim::ExternalController::describe(&c);
    world.set_controller(index, Controller::External(Box::new(c)))?;
    Ok(what)
}

/// The chip's fault, if it has one.
pub fn fault(world: &World, index: usize) -> Option<String> {
    world
        .external::<ChipController>(index)
        .and_then(|c| c.fault().map(String::from))
}

/// A world stepped as a teaching session with the chip in its chaser's slot; the serial line
/// goes to the chip's UART.
pub struct AvrHost {
    pub lesson: Lesson<SimPupil>,
    pub index: usize,
    /// The chip's EEPROM is kept in this file (written whenever it changes).
    pub eeprom: Option<(std::path::PathBuf, Vec<u8>)>,
    /// Set when the chip stops (then the serving ends and [`AvrHost::check`] says why).
    pub stop: Arc<AtomicBool>,
}

impl AvrHost {
    fn chip(&mut self) -> Option<&mut ChipController> {
        let i = self.index;
        self.lesson
            .pupil_mut()
            .world_mut()
            .external_mut::<ChipController>(i)
    }

    /// Fail if the chip stopped.
    pub fn check(&self) -> anyhow::Result<()> {
        match fault(self.lesson.pupil().world(), self.index) {
            Some(f) => bail!("the simulated chip stopped: {f}"),
            None => Ok(()),
        }
    }
}

impl AvrHost {
    /// Write the chip's EEPROM to its file if it changed (temporary file, then rename).
    fn keep_eeprom(&mut self) -> anyhow::Result<()> {
        let Some(bytes) = self.chip().map(|c| c.chip().eeprom()) else {
            return Ok(());
        };
        let Some((path, last)) = self.eeprom.as_mut() else {
            return Ok(());
        };
        if *last == bytes {
            return Ok(());
        }
        let tmp = path.with_extension("tmp");
        std::fs::write(&tmp, &bytes)
            .and_then(|()| std::fs::rename(&tmp, &*path))
            .with_context(|| format!("cannot write the EEPROM image {}", path.display()))?;
        *last = bytes;
        Ok(())
    }
}

impl SerialRobot for AvrHost {
    fn control_step(&mut self) {
        if let Err(e) = self.lesson.step(&mut Nobody) {
            eprintln!("teachbots emulate: {e}");
        }
        if self.check().is_err() {
            self.stop.store(true, Ordering::Relaxed);
        }
        if let Err(e) = self.keep_eeprom() {
            eprintln!("teachbots emulate: {e:#}");
            self.stop.store(true, Ordering::Relaxed);
        }
    }
    fn receive(&mut self, _rx: &mut Receiver, bytes: &[u8], out: &mut Vec<u8>) {
        if let Some(c) = self.chip() {
            c.chip_mut().uart_send(bytes);
            out.extend(c.chip_mut().uart_take());
        }
    }
    fn sent(&mut self, out: &mut Vec<u8>) {
        if let Some(c) = self.chip() {
            out.extend(c.chip_mut().uart_take());
        }
    }
}

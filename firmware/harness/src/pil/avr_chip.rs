//! [`AvrChip`]: a robot program's ELF on simavr, one of the [`Chip`]s of processor in the
//! loop (split from `pil.rs`).

use std::path::{Path, PathBuf};

use anyhow::{Context as _, bail};
use teachbots_brain::{Config, Lights, MotorCommand, Output, Payload, SensorModel};
use teachbots_link::wire::TableImage;
use teachbots_onboard::inputs::Readings;
use teachbots_onboard::pins::{self, Role};
use teachbots_onboard::{cal, ir, report, store};

use super::{Board, CHASER_ID, Chip, MemEeprom, millivolts, wheel_speed};
use crate::{Sim, elf};

/// A robot program's ELF on simavr.
#[derive(Debug)]
pub struct AvrChip {
    sim: Sim,
    board: Board,
    elf: PathBuf,
    step_at: u16,
    ir_at: u16,
    report_at: u16,
    /// The next control step the chip will run.
    next: u32,
    /// Cycles of two control steps: no step within them is a fault.
    patience: u64,
    /// Bytes the program sent on its UART, not taken yet.
    sent: Vec<u8>,
    /// The brain's settings and the control step (ms) the image is built with.
    settings: (Config, u32),
}

impl AvrChip {
    /// Load `elf` on simavr for its board, with this EEPROM (None: erased, a new chip), and
    /// run it to its first control step. The chip takes a chaser's slot: an image whose
    /// program is another robot's (the target's, read from the ID it transmits after boot) is
    /// refused with a message. The settings it runs with are read from its symbols
    /// ([`Chip::settings`]; [`ChipController::fitted`] refuses a world that does not match).
    pub fn load(elf_path: &Path, eeprom: Option<&MemEeprom>) -> anyhow::Result<Self> {
        let board = Board::of_elf(elf_path)?;
        let syms = elf::symbols(elf_path)?;
        let sim = Sim::load(board.name(), elf_path, board.freq())?;
        let at = |name: &str| {
            elf::address(&syms, name).with_context(|| {
                format!(
                    "{}: not a teachbots robot program (no {name})",
                    elf_path.display()
                )
            })
        };
        // The image names what it is built as in absolute symbols (`src/program.rs`).
        let flag = |name: &str| at(name).map(|v| v != 0);
        let config = cal::image_config(flag("TEACHBOTS_TONES")?, flag("TEACHBOTS_TEACH")?);
        let step_ms = u32::from(at("TEACHBOTS_STEP_MS")?);
        let mut c = Self {
            sim,
            board,
            elf: elf_path.to_path_buf(),
            step_at: at("TEACHBOTS_STEP")?,
            ir_at: at("TEACHBOTS_IR")?,
            report_at: at("TEACHBOTS_REPORT")?,
            next: 0,
            patience: u64::from(board.freq()) * 64 / 1000,
            sent: Vec::new(),
            settings: (config, step_ms),
        };
        if let Some(e) = eeprom {
            c.sim.set_eeprom(0, &e.0);
        }
        // No stack watch in the loop (the report measures the stack on its own runs).
        c.sim.lean(true);
        // The buttons right and left are on INT0/INT1's pins (PD2, PD3), and the program
        // enables no external interrupt: a held button need not be polled every cycle.
        c.sim.level_poll(false);
        let map = board.map();
        if map.at(Role::ShiftData).is_some() {
            // Lights and direction pins through a 74HC595 (data, latch, clock pins).
            let [(port, data), (_, latch), (_, clock)] =
                [Role::ShiftData, Role::ShiftLatch, Role::ShiftClock].map(|r| map.port_bit(r));
            c.sim.watch_595(char::from(port), data, latch, clock);
        }
        c.feed(&Readings::default());
        c.boot()?;
        // The program publishes its own ID (its payload's sender) before its set-up.
        let id = c.sim.peek(c.ir_at + ir::TX_FROM as u16, 1).first().copied();
        if id != Some(CHASER_ID) {
            let who = match id {
                Some(cal::TARGET_ID) => {
                    format!("the target's program (robot ID {})", cal::TARGET_ID)
                }
                Some(i) => format!("the program of robot ID {i}"),
                None => "no robot program".to_string(),
            };
            bail!(
                "{}: {who}, not the chaser's (ID {CHASER_ID}): it cannot take a chaser's controller slot",
                elf_path.display()
            );
        }
        Ok(c)
    }

    /// Run the start-up code (it sets the step marker to "no step yet", `u32::MAX`) and the
    /// program's set-up, until its UART receives (bytes sent before that are lost, as on a
    /// robot being switched on).
    fn boot(&mut self) -> anyhow::Result<()> {
        self.sim.poke(self.step_at, &[0; 4]);
        let ucsrb = self.board.map().regs.ucsrb;
        self.sim.poke(ucsrb, &[0]);
        let started = self
            .sim
            .run_until(self.step_at, 0xFF, self.patience)
            .and_then(|()| self.sim.run_until(ucsrb, 0x98, self.patience));
        started.map_err(|e| anyhow::anyhow!("{}: did not start ({e:?})", self.elf.display()))?;
        self.stop_carrier();
        self.next = 0;
        Ok(())
    }

    /// Stop the IR carrier's timer, which the set-up just started (its clock select to 0, as
    /// a write by the program would).
    ///
    /// The carrier (Timer 0 in CTC mode, a compare every 72 cycles on the ATmega16, 144 on
    /// the ATmega328P, toggling OC0A there) is a square wave that nothing in the simulated
    /// world listens to: the world hears the payload from the IR mailbox and the target's
    /// strength from its own model. The program never reads Timer 0 back and enables none of
    /// its interrupts, so without it the program runs the same instructions on the same
    /// cycles. Simulated, its events cost more than the program: with them the ATmega328P's
    /// loop took 3.1× the host instructions (callgrind, `bench firmware`). The E3 arm's test (`tests/e3.rs`, the AVR chaser bit for bit with
    /// the host build) checks that the chip decides the same.
    fn stop_carrier(&mut self) {
        let at = self.board.map().regs.carrier_clock;
        let v = self.sim.peek(at, 1)[0];
        self.sim.io_write(at, v & !0x07);
    }

    /// The board.
    pub fn board(&self) -> Board {
        self.board
    }

    /// The simulator.
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The simulator, mutably.
    pub fn sim_mut(&mut self) -> &mut Sim {
        &mut self.sim
    }

    /// Reset the chip (SRAM and EEPROM keep their contents): it boots again.
    pub fn reset(&mut self) -> anyhow::Result<()> {
        self.sent.extend(self.sim.uart_take());
        self.sim.reset();
        self.boot()
    }

    /// The latest control step's number (`u32::MAX` before the first).
    pub fn step_number(&self) -> u32 {
        u32::from_le_bytes(
            self.sim
                .peek(self.step_at, 4)
                .try_into()
                .unwrap_or([0xFF; 4]),
        )
    }

    /// Set the pins and the ADC to these readings, where the board's pin map puts them.
    fn feed(&mut self, r: &Readings) {
        let map = self.board.map();
        for (&role, &d) in Role::DISTANCE.iter().zip(r.distance.iter()) {
            // The program reads the top 8 bits of the 10-bit conversion.
            self.sim.adc(map.adc(role), millivolts(u16::from(d) << 2));
        }
        let tones = self.tones_image();
        self.sim
            .adc(map.adc(Role::ReceiverLeft), millivolts(r.magnitude[0]));
        let right = map.at(Role::ReceiverRight);
        // A pin that is the right receiver in one model and a tone detector in the other
        // (the ATmega328P's A5) takes the right receiver's reading in the pair model only.
        let shared = |role: Role| map.at(role) == right;
        if !(tones && Role::TONES.into_iter().any(shared)) {
            self.sim
                .adc(map.adc(Role::ReceiverRight), millivolts(r.magnitude[1]));
        }
        for (i, role) in (0_u8..).zip(Role::TONES) {
            let fired = r.tones & (1 << i) != 0;
            if shared(role) && !tones {
                continue;
            }
            match map.at(role) {
                // Active-low detector outputs read through the ADC.
                Some(pins::At::Adc(ch) | pins::At::Port { adc: Some(ch), .. }) => {
                    self.sim.adc(ch, if fired { 0 } else { 5000 });
                }
                // Active-low detector outputs on port pins.
                Some(pins::At::Port {
                    port,
                    bit,
                    adc: None,
                }) => {
                    self.sim.pin(char::from(port), bit, !fired);
                }
                Some(pins::At::Shift(_)) | None => {}
            }
        }
        for (i, (port, bit)) in self.board.buttons().into_iter().enumerate() {
            self.sim.pin(port, bit, r.buttons & (1 << i) == 0);
        }
    }

    /// Whether the image senses with the tone detectors (its symbols say so from the start;
    /// the report mailbox only after its first step).
    fn tones_image(&self) -> bool {
        matches!(self.settings.0.sense.model, SensorModel::Tones(_))
    }

    /// The wheels and lights as the pins show them, where the board's pin map puts them.
    fn pins(&self) -> (MotorCommand, Lights) {
        let map = self.board.map();
        let (left, right) = (
            self.sim.peek(map.regs.ocr1al, 1)[0],
            self.sim.peek(map.regs.ocr1bl, 1)[0],
        );
        let q = if map.at(Role::ShiftData).is_some() {
            self.sim.shift_register()
        } else {
            0
        };
        let high = |role: Role| match map.at(role) {
            Some(pins::At::Port { port, bit, .. }) => map
                .port_register(port)
                .is_some_and(|at| self.sim.peek(at, 1)[0] & (1 << bit) != 0),
            Some(pins::At::Shift(b)) => q & (1 << b) != 0,
            Some(pins::At::Adc(_)) | None => false,
        };
        let lights = (0_u8..)
            .zip(Role::LIGHTS)
            .fold(0, |l, (i, role)| l | u8::from(high(role)) << i);
        (
            MotorCommand {
                left: wheel_speed(left, high(Role::DirectionLeft)),
                right: wheel_speed(right, high(Role::DirectionRight)),
            },
            Lights(lights),
        )
    }
}

impl Chip for AvrChip {
    fn step(&mut self, r: &Readings, heard: Option<Payload>) -> anyhow::Result<Output> {
        self.feed(r);
        if let Some(p) = heard {
            // As a receiver driver: sender and captive first, then the flag.
            self.sim
                .poke(self.ir_at + ir::RX_FROM as u16, &[p.from, p.captive]);
            self.sim.poke(self.ir_at + ir::RX_FLAG as u16, &[1]);
        }
        let want = self.next;
        let low = (want & 0xFF) as u8;
        match self.sim.run_until(self.step_at, low, self.patience) {
            Ok(()) => {}
            Err(crate::Stop::Timeout) => bail!(
                "{}: the program ran no control step {want} within {} ms (pc {:#x})",
                self.elf.display(),
                self.patience * 1000 / u64::from(self.board.freq()),
                self.sim.pc()
            ),
            Err(crate::Stop::Crashed(pc)) => {
                bail!("{}: the core stopped at pc {pc:#x}", self.elf.display())
            }
        }
        self.sent.extend(self.sim.uart_take());
        self.next = want.wrapping_add(1);
        let (motor, lights) = self.pins();
        let tx = self.sim.peek(self.ir_at, ir::LEN as u16);
        let m = self.mailbox().with_context(|| {
            format!("{}: the report mailbox does not decode", self.elf.display())
        })?;
        Ok(Output {
            motor,
            lights,
            payload: Payload {
                from: tx[ir::TX_FROM],
                captive: tx[ir::TX_CAPTIVE],
            },
            report: m.report,
        })
    }

    fn mailbox(&self) -> Option<report::Decoded> {
        let b = self.sim.peek(self.report_at, report::LEN as u16);
        report::decode(&b.try_into().ok()?)
    }

    fn tables(&self) -> TableImage {
        if self.step_number() == u32::MAX {
            // No step yet, so no report mailbox: the tables it restores at power-on.
            return MemEeprom(self.eeprom()).restored_tables();
        }
        let mut img = TableImage::EMPTY;
        if let Some(m) = self.mailbox() {
            let a = self.sim.peek(m.avoid_at, 48);
            let f = self.sim.peek(m.follow_at, 36);
            img.avoid.as_flattened_mut().copy_from_slice(&a);
            img.follow.as_flattened_mut().copy_from_slice(&f);
        }
        img
    }

    fn load(&mut self, img: &TableImage) -> anyhow::Result<()> {
        let e = MemEeprom::with_tables(img);
        self.sim.set_eeprom(0, &e.0);
        self.reset()
    }

    fn describe(&self) -> String {
        format!(
            "{} on simavr ({} at {} MHz)",
            self.elf.display(),
            self.board.name(),
            self.board.freq() / 1_000_000
        )
    }

    fn fresh(&self) -> anyhow::Result<Box<dyn Chip>> {
        let e = self.sim.eeprom(0, u32::from(store::EEPROM_BYTES));
        Ok(Box::new(Self::load(&self.elf, Some(&MemEeprom(e)))?))
    }

    fn eeprom(&self) -> Vec<u8> {
        self.sim.eeprom(0, u32::from(store::EEPROM_BYTES))
    }

    /// Named by the image's symbols `TEACHBOTS_TONES`, `TEACHBOTS_TEACH` and
    /// `TEACHBOTS_STEP_MS` ([`cal::image_config`]).
    fn settings(&self) -> (Config, u32) {
        self.settings
    }

    fn cycles(&self) -> u64 {
        self.sim.cycle()
    }

    /// Delivered at the program's line rate while it runs.
    fn uart_send(&mut self, bytes: &[u8]) {
        self.sim.uart_send(bytes);
    }

    fn uart_take(&mut self) -> Vec<u8> {
        let mut v = std::mem::take(&mut self.sent);
        v.extend(self.sim.uart_take());
        v
    }
}

//! # teachbots-chip — the robot program as a chip
//!
//! A robot program (`teachbots-onboard`'s `Robot`, as the firmware runs it) behind the small
//! [`Chip`] interface: one control step on the readings its pins and ADC see, its EEPROM, its
//! UART. Two chips implement it: [`HostChip`], the program compiled for the host, and
//! teachbots-simavr's `AvrChip`, the program's AVR image on simavr (processor in the loop),
//! which must match the host build bit for bit. Either one sits in a simulated world's
//! controller slot ([`ChipController`]) and is served on a serial line ([`serve`]): the x86
//! emulator (`teachbots emulate`), the AVR image and processor in the loop answer the
//! protocol through the same code, the robot's own.
//!
//! Each control step of the world:
//!
//! * **readings as the pins and the ADC see them** ([`Quantiser`]): the four distance
//!   readings (8 bits) as ADC millivolts on ADC0–3; the target as the chip's receivers hear
//!   it — only [`cal::TARGET_CARRIER`], the receiver pair's strengths scaled from the world's
//!   `K / L²` to the chip's 10-bit ADC counts (`cal::PAIR.k`), saturating at 1023; the tone
//!   model's detectors as digital decisions and their average as one ADC magnitude; the
//!   payload heard on that carrier written into the IR mailbox (`TEACHBOTS_IR`, as a receiver
//!   driver would); the teacher's advice as the remote's action button held, and a mode
//!   change as the learn or test button pressed for two steps (the firmware debounces);
//! * the chip runs its next control step (an AVR image: until its own 32 ms timer has
//!   fired and the step is done);
//! * **what it does, from its pins**: the wheels from the PWM compare registers and the
//!   direction pins, the lights from their port (ATmega328P: from the 74HC595 the program
//!   shifts them into), the IR payload from the mailbox; what no pin shows — behaviour,
//!   state, action, reward — and where the tables are from the report mailbox
//!   (`TEACHBOTS_REPORT`, `teachbots_onboard::report`).
//!
//! The world runs no brain of its own for that robot. The chip keeps its own configuration
//! (`cal::CONFIG`), random generator and clock; `interrupt` and `reset_episode` reach it
//! not at all (a real robot is not told that its target was carried elsewhere). Loading
//! tables writes them into the EEPROM as the firmware's own record and resets the chip.

use std::path::Path;

use anyhow::bail;
use teachbots_brain::{
    AvoidTable, ChaserBrain, Config, FollowAction, FollowTable, Lights, Mode, MotorCommand, Output,
    Payload, QTable, Raw, SensorModel,
};
use teachbots_link::wire::{Frame, Message, StateReport, TableImage};
use teachbots_onboard::brains::Brain;
use teachbots_onboard::inputs::{Readings, button};
use teachbots_onboard::link::Link;
use teachbots_onboard::pins::{self, Role};
use teachbots_onboard::robot::Robot;
use teachbots_onboard::store::{self, Eeprom};
use teachbots_onboard::{cal, ir, report};
use teachbots_sim::{ControlInput, ExternalController};

mod fit;
pub use fit::host_chip_for;
mod serve;
pub use serve::{STEP_MS, SerialRobot, WorldChip, serve};

/// Bytes of the robot program's EEPROM image (its two table records).
pub const EEPROM_BYTES: u16 = store::EEPROM_BYTES;

/// The chaser program's robot ID (its IR carrier), `crates/onboard/src/cal.rs`.
pub const CHASER_ID: u8 = cal::CHASER_ID;

/// The boards a robot program is built for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Board {
    /// ATmega16 at 8 MHz (the ATmega8535's successor).
    Atmega16,
    /// ATmega328P at 16 MHz (Arduino Uno, Nano).
    Atmega328p,
}

impl Board {
    /// The board of an image built by `scripts/firmware build`, from its file name
    /// (`atmega16*.elf`, `atmega328p*.elf`).
    pub fn of_elf(path: &Path) -> anyhow::Result<Self> {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if name.starts_with("atmega328p") {
            Ok(Self::Atmega328p)
        } else if name.starts_with("atmega16") {
            Ok(Self::Atmega16)
        } else {
            bail!(
                "{}: cannot tell the board from the file name (scripts/firmware build names the images atmega16*.elf and atmega328p*.elf)",
                path.display()
            )
        }
    }

    /// Its pin map (with its name, clock and register addresses): `crates/onboard/src/pins.rs`,
    /// the table the board's own code is checked against.
    pub fn map(self) -> &'static pins::Map {
        match self {
            Self::Atmega16 => &pins::ATMEGA16,
            Self::Atmega328p => &pins::ATMEGA328P,
        }
    }

    /// Its name (= simavr's core).
    pub fn name(self) -> &'static str {
        self.map().name
    }

    /// CPU clock, Hz.
    pub fn freq(self) -> u32 {
        self.map().f_cpu
    }

    /// The input pins (port, bit) of the remote's buttons, in [`button`]'s bit order
    /// (right, left, forward, stop, learn, test); all active low.
    pub fn buttons(self) -> [(char, u8); 6] {
        Role::BUTTONS.map(|r| {
            let (port, bit) = self.map().port_bit(r);
            (char::from(port), bit)
        })
    }
}

/// ADC millivolts that read as the 10-bit code `c` (AVCC = AREF = 5 V; simavr converts
/// `mV · 1023 / 5000`, truncating, checked by the `adc_codes_round_trip` test): the smallest
/// voltage of the code.
pub fn millivolts(c: u16) -> u32 {
    (u32::from(c.min(1023)) * 5000).div_ceil(1023)
}

/// How the chip's sensors read the world: the world's sensor model and scales.
#[derive(Clone, Copy, Debug)]
pub struct Quantiser {
    /// The world's `K` of the receiver pair (`S = K / L²`).
    world_k: u32,
    /// The tone model: the world's detector threshold and too-close magnitude.
    tones: Option<(u32, u32)>,
}

impl Quantiser {
    /// For a world running `cfg` (its sensor model is the one the chip must carry).
    pub fn for_world(cfg: &Config) -> Self {
        match cfg.sense.model {
            SensorModel::Pair(p) => Self {
                world_k: p.k.max(1),
                tones: None,
            },
            SensorModel::Tones(t) => Self {
                world_k: 1,
                tones: Some((t.detect.enter.max(1) as u32, t.close.enter.max(1) as u32)),
            },
        }
    }

    /// What the chip's readings make of the world's, in one line (for a report).
    pub fn describe(&self) -> String {
        let dist =
            "distances: the world's 8-bit readings, as the top 8 bits of a 10-bit ADC conversion";
        match self.tones {
            None => format!(
                "{dist}; target: the receiver pair's strengths scaled by the chip's K / the world's K = {} / {} and rounded to 10-bit ADC counts, at most 1023",
                cal::PAIR.k,
                self.world_k
            ),
            Some((detect, close)) => format!(
                "{dist}; target: each tone detector a yes/no at the world's level {detect}, their mean magnitude scaled so the world's too-close level {close} is the chip's {} (10-bit ADC counts, at most 1023)",
                cal::TONES.close.enter
            ),
        }
    }

    /// Whether the world senses with tone detectors.
    pub fn tones(&self) -> bool {
        self.tones.is_some()
    }

    /// The board's readings of the world's `raw` (no buttons) and the payload heard.
    ///
    /// Receiver pair: a strength `s` reads `round(s · cal::PAIR.k / K)` ADC counts, at most
    /// 1023. Tone model: a detector fires when its strength reaches the world's `detect`
    /// level (the detector's own decision, no hysteresis), and the averaged magnitude reads
    /// so that the world's too-close level is the chip's (`cal::TONES.close`).
    pub fn readings(&self, raw: &Raw) -> (Readings, Option<Payload>) {
        let mut r = Readings {
            distance: raw.distance,
            ..Readings::default()
        };
        let ch = raw
            .ir
            .channels()
            .iter()
            .find(|c| c.carrier == cal::TARGET_CARRIER);
        let Some(ch) = ch else {
            return (r, None);
        };
        let adc = |v: u64| v.min(1023) as u16;
        match self.tones {
            None => {
                let k = u64::from(self.world_k);
                let scale = |s: u32| adc((u64::from(s) * u64::from(cal::PAIR.k) + k / 2) / k);
                r.magnitude = [scale(ch.strength[0]), scale(ch.strength[1])];
            }
            Some((detect, close)) => {
                for (i, &s) in ch.strength.iter().enumerate() {
                    if s >= detect {
                        r.tones |= 1 << i;
                    }
                }
                let avg = ch.strength.iter().map(|&s| u64::from(s)).sum::<u64>() / 3;
                let chip_close = cal::TONES.close.enter.max(1) as u64;
                r.magnitude[0] = adc((avg * chip_close + u64::from(close) / 2) / u64::from(close));
            }
        }
        (r, ch.payload)
    }
}

/// The remote's button of an advice.
pub fn advice_button(a: Option<FollowAction>) -> u8 {
    match a {
        Some(FollowAction::TurnRight) => button::RIGHT,
        Some(FollowAction::TurnLeft) => button::LEFT,
        Some(FollowAction::Forward) => button::FORWARD,
        Some(FollowAction::Stop) => button::STOP,
        None => 0,
    }
}

/// A wheel's speed (−100..=100 %) from its PWM compare value and direction pin: the inverse
/// of the firmware's `duty = |v| · PWM_FULL / 100` (one duty per speed, so it is exact).
pub fn wheel_speed(duty: u8, backwards: bool) -> i8 {
    let v = (u32::from(duty) * 100)
        .div_ceil(u32::from(cal::PWM_FULL))
        .min(100) as i8;
    if backwards { -v } else { v }
}

/// An EEPROM image in memory (the firmware's record written on the host).
#[derive(Clone, Debug)]
pub struct MemEeprom(pub Vec<u8>);

impl MemEeprom {
    /// Erased (all `0xFF`, as a new chip).
    pub fn erased() -> Self {
        Self(vec![0xFF; usize::from(store::EEPROM_BYTES)])
    }

    /// Erased, then the firmware's record of `img` written (as the robot saves it).
    pub fn with_tables(img: &TableImage) -> Self {
        let mut e = Self::erased();
        let mut s = store::Saver::new(None);
        s.start();
        while !s.work(&mut e, |i| store::image_byte(img, i)) {}
        e
    }
}

impl MemEeprom {
    /// The tables a robot program restores from this EEPROM at power-on (the newer intact
    /// record; all zero when there is none), as `Robot::restore` finds them.
    pub fn restored_tables(&self) -> TableImage {
        let mut e = self.clone();
        let mut img = TableImage::EMPTY;
        if let (_, Some((base, _))) = store::find(&mut e) {
            let n = img.avoid.as_flattened().len();
            for (i, b) in img.avoid.as_flattened_mut().iter_mut().enumerate() {
                *b = store::stored_byte(&mut e, base, i);
            }
            for (i, b) in img.follow.as_flattened_mut().iter_mut().enumerate() {
                *b = store::stored_byte(&mut e, base, n + i);
            }
        }
        img
    }
}

impl Eeprom for MemEeprom {
    fn read(&mut self, addr: u16) -> u8 {
        self.0.get(usize::from(addr)).copied().unwrap_or(0xFF)
    }
    fn ready(&mut self) -> bool {
        true
    }
    fn write(&mut self, addr: u16, value: u8) {
        if let Some(b) = self.0.get_mut(usize::from(addr)) {
            *b = value;
        }
    }
}

/// A robot program's chip: one control step at a time.
pub trait Chip: Send + Sync + std::fmt::Debug {
    /// One control step on these readings (buttons included) and the payload heard.
    fn step(&mut self, r: &Readings, heard: Option<Payload>) -> anyhow::Result<Output>;
    /// The report mailbox of the latest step.
    fn mailbox(&self) -> Option<report::Decoded>;
    /// The tables as the brain has them now.
    fn tables(&self) -> TableImage;
    /// Write the tables into the EEPROM (the firmware's record) and reset the chip.
    fn load(&mut self, img: &TableImage) -> anyhow::Result<()>;
    /// One line: what runs.
    fn describe(&self) -> String;
    /// A fresh chip of the same kind with the same EEPROM, reset.
    fn fresh(&self) -> anyhow::Result<Box<dyn Chip>>;
    /// The EEPROM's bytes (the firmware's records, `store::EEPROM_BYTES`).
    fn eeprom(&self) -> Vec<u8>;
    /// The brain's settings the program runs with (its sensor model among them) and its
    /// control step, ms.
    fn settings(&self) -> (Config, u32);
    /// The state report of the latest step as the program would send it (None: a chip whose
    /// step counter cannot be read without asking over its UART).
    fn state(&self) -> Option<StateReport> {
        None
    }
    /// Clock cycles run since power-on (0 for a chip that has no clock).
    fn cycles(&self) -> u64 {
        0
    }
    /// Queue bytes for the program's UART (a chip with no UART drops them).
    fn uart_send(&mut self, _bytes: &[u8]) {}
    /// The bytes the program sent on its UART since the last call.
    fn uart_take(&mut self) -> Vec<u8> {
        Vec::new()
    }
}

/// The chaser's robot program compiled for the host: the reference the AVR image must
/// match (the differential test says its decisions are the chip's). `B` is the program's
/// brain: [`ChaserBrain`] for `<board>.elf`, [`TeachChaser`](teachbots_onboard::brains::TeachChaser) for `<board>-teach.elf`.
#[derive(Clone, Debug)]
pub struct HostChip<B = ChaserBrain> {
    robot: Box<Robot<B>>,
    eeprom: MemEeprom,
    /// The link's receiver (the program's `RECEIVER`: power-on reads the EEPROM through it).
    link: Box<Link>,
    /// The replies sent on the UART (`00`, COBS bytes, `00`, as the program's `Tx` sends
    /// them), not taken yet.
    sent: Vec<u8>,
}

impl<B: Brain> HostChip<B> {
    /// Power-on with this EEPROM.
    pub fn new(eeprom: MemEeprom) -> Self {
        let mut c = Self {
            robot: Box::new(Robot::new()),
            eeprom,
            link: Box::new(Link::new()),
            sent: Vec::new(),
        };
        c.robot.restore(&mut c.eeprom, &mut c.link);
        c
    }

    /// The robot program.
    pub fn robot(&self) -> &Robot<B> {
        &self.robot
    }
}

impl<B: Brain + Clone + std::fmt::Debug + Send + Sync + 'static> Chip for HostChip<B> {
    fn step(&mut self, r: &Readings, heard: Option<Payload>) -> anyhow::Result<Output> {
        // As the board takes it from the IR mailbox (`shared::ir_heard`): IDs out of range
        // are line noise, not a payload.
        let heard = heard.and_then(|p| ir::heard([1, p.from, p.captive]));
        let out = *self.robot.control_step(r, heard);
        // One byte of a pending save per step, as the program does.
        self.robot.eeprom_work(&mut self.eeprom);
        Ok(out)
    }
    fn mailbox(&self) -> Option<report::Decoded> {
        report::decode(&self.robot.report_mailbox())
    }
    fn state(&self) -> Option<StateReport> {
        Some(self.robot.report())
    }
    fn tables(&self) -> TableImage {
        let b = self.robot.brain();
        TableImage {
            avoid: *b.avoid_rows(),
            follow: *b.follow_rows(),
        }
    }
    fn load(&mut self, img: &TableImage) -> anyhow::Result<()> {
        let sent = std::mem::take(&mut self.sent);
        *self = Self::new(MemEeprom::with_tables(img));
        self.sent = sent;
        Ok(())
    }
    fn describe(&self) -> String {
        let tones = matches!(B::CONFIG.sense.model, SensorModel::Tones(_));
        let image = match (tones, B::CONFIG == cal::image_config(tones, true)) {
            (false, false) => "<board>.elf",
            (false, true) => "<board>-teach.elf",
            (true, false) => "<board>-tones.elf",
            (true, true) => "<board>-teach-tones.elf",
        };
        format!("the chaser's robot program compiled for the host (the program of {image})")
    }
    fn fresh(&self) -> anyhow::Result<Box<dyn Chip>> {
        Ok(Box::new(Self::new(self.eeprom.clone())))
    }
    fn eeprom(&self) -> Vec<u8> {
        self.eeprom.0.clone()
    }
    fn settings(&self) -> (Config, u32) {
        (B::CONFIG, cal::STEP_MS)
    }
    /// Received between two control steps, all of them (the program takes each byte as it
    /// arrives, and none while a reply is going out: a host that waits for each reply, as
    /// the protocol's host does, sees the same replies).
    fn uart_send(&mut self, bytes: &[u8]) {
        for &b in bytes {
            if let Some(reply) = self.robot.receive(&mut self.link, b) {
                self.sent.push(0);
                self.sent.extend_from_slice(reply);
                self.sent.push(0);
            }
        }
    }
    fn uart_take(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.sent)
    }
}

/// What differs between the settings a robot program runs with (`image`, its control step
/// `image_step_ms`) and those of the world it is put in, one line each (empty: it fits).
///
/// The sensor model must be the same kind (receiver pair or tone detectors); its calibration
/// (`K`, the tone levels) may differ, since the [`Quantiser`] translates the world's strengths
/// into the chip's ADC counts. Every other brain setting and the control step must be equal.
pub fn misfit(
    image: &Config,
    image_step_ms: u32,
    world: &Config,
    world_step_ms: u32,
) -> Vec<String> {
    let mut out = Vec::new();
    let model = |c: &Config| match c.sense.model {
        SensorModel::Pair(_) => "the receiver pair (`pair`)",
        SensorModel::Tones(_) => "the tone detectors (`tones`)",
    };
    if model(image) != model(world) {
        out.push(format!(
            "sensor model (brain.sense.model): the image senses the target with {}, the world with {}",
            model(image),
            model(world)
        ));
    }
    if image_step_ms != world_step_ms {
        out.push(format!(
            "control step (physics.control_step_ms): the image's is {image_step_ms} ms, the world's {world_step_ms} ms"
        ));
    }
    macro_rules! fields {
        ($($($f:ident).+),* $(,)?) => {$(
            if image.$($f).+ != world.$($f).+ {
                out.push(format!(
                    "brain.{}: the image's is {:?}, the world's {:?}",
                    stringify!($($f).+).replace(' ', ""),
                    image.$($f).+,
                    world.$($f).+
                ));
            }
        )*};
    }
    fields!(
        sense.proximity,
        sense.angle,
        sense.too_close,
        sense.too_far,
        sense.targets,
        test_selection,
        follow_rule,
        follow_reward,
        avoid_reward,
        avoid_gain,
        follow_gain,
        capture_hold_ms,
        lock_limit_ms,
        give_way_ms,
        escape_ms,
        hold_steps,
        advice_grace_steps,
        drive.forward,
        drive.turn,
        drive.follow_turn,
    );
    // A setting added to `Config` later and not named above still counts.
    let mut same_model = *world;
    same_model.sense.model = image.sense.model;
    if out.is_empty() && same_model != *image {
        out.push(format!(
            "brain settings: the image's are {image:?}, the world's {world:?}"
        ));
    }
    out
}

/// A chip in a world robot's controller slot: the world's readings in (through a
/// [`Quantiser`] and the remote's buttons), what the chip's pins and mailboxes say out.
#[derive(Debug)]
pub struct ChipController {
    chip: Box<dyn Chip>,
    q: Quantiser,
    /// A mode button held for the next steps: (button, steps left).
    press: Option<(u8, u8)>,
    /// The mode asked for while its button is still being pressed.
    wanted: Option<Mode>,
    mode: Mode,
    avoid: AvoidTable,
    follow: FollowTable,
    fault: Option<String>,
    steps: u64,
    teaching: Teaching,
    /// Whether the world's jumps reach the chip ([`told_of_jumps`](Self::told_of_jumps)).
    jumps: bool,
    /// The next request's sequence number (requests this controller sends on the UART).
    seq: u8,
}

/// How the world's teacher reaches the chip.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Teaching {
    /// The remote's buttons (a real robot's remote; the firmware debounces them).
    Remote,
    /// Protocol requests on the chip's UART, as `teachbots robot teach` sends them: an
    /// advise request (held until replaced) when the advice changes, a set-mode request for
    /// a mode. The replies are dropped.
    Link {
        /// The advice last sent.
        sent: Option<FollowAction>,
    },
}

impl ChipController {
    /// `chip` in a world that runs `cfg`.
    pub fn new(chip: Box<dyn Chip>, cfg: &Config) -> Self {
        let mut c = Self {
            chip,
            q: Quantiser::for_world(cfg),
            press: None,
            wanted: None,
            mode: Mode::TEST,
            avoid: QTable::zeroed(),
            follow: QTable::zeroed(),
            fault: None,
            steps: 0,
            teaching: Teaching::Remote,
            jumps: false,
            seq: 0,
        };
        c.refresh();
        c
    }

    /// The world's jumps (a robot picked up and set down elsewhere: a placement by hand, the
    /// training target's relocation) reach the chip as a jumped request on its UART, which
    /// ends its segment in progress unrewarded, as the world's own brains end theirs
    /// (`ChaserBrain::interrupt`): then the chip learns from what the simulator's brain
    /// learns from. This controller is then a host on the chip's line, and its replies are
    /// dropped: not for a chip whose UART another host is using (`emulate`'s pty).
    pub fn told_of_jumps(mut self) -> Self {
        self.jumps = true;
        self
    }

    /// The world's teacher reaches the chip over its UART, as `teachbots robot teach` does
    /// (an advise request when the advice changes, a set-mode request for a mode), instead of
    /// by the remote's buttons. This controller is then the line's only host: the replies,
    /// and anything else the program sends on its UART, are dropped. The world's jumps reach
    /// the chip only if told so as well ([`told_of_jumps`](Self::told_of_jumps)): a robot
    /// taught by `robot teach` over a line hears of no jump but the person's own
    /// (`teachbots robot jumped`).
    pub fn taught_over_link(mut self) -> Self {
        self.teaching = Teaching::Link { sent: None };
        self
    }

    /// Send `msg` on the chip's UART as a host would; its reply is dropped.
    fn request(&mut self, msg: Message) {
        let f = Frame::new(self.seq, msg).encode();
        self.seq = self.seq.wrapping_add(1);
        self.chip.uart_send(f.as_bytes());
        drop(self.chip.uart_take());
    }

    /// `chip` in robot `index`'s slot of `world`, refused with a message naming each
    /// difference ([`misfit`]) unless the chip's program runs with the world's sensor model,
    /// control step and brain settings.
    pub fn fitted(chip: Box<dyn Chip>, world: &teachbots_sim::World) -> anyhow::Result<Self> {
        let (cfg, step_ms) = chip.settings();
        let diff = misfit(&cfg, step_ms, world.config(), world.step_ms());
        if !diff.is_empty() {
            bail!(
                "{} does not fit the world of scenario `{}`: {}",
                chip.describe(),
                world.scenario().name,
                diff.join("; ")
            );
        }
        Ok(Self::new(chip, world.config()))
    }

    fn refresh(&mut self) {
        let t = self.chip.tables();
        self.avoid = QTable::from_rows(t.avoid);
        self.follow = QTable::from_rows(t.follow);
        if let Some(m) = self.chip.mailbox() {
            self.mode = m.mode;
        }
    }

    /// The chip.
    pub fn chip(&self) -> &dyn Chip {
        self.chip.as_ref()
    }

    /// The chip, mutably (its UART, for a serial line).
    pub fn chip_mut(&mut self) -> &mut dyn Chip {
        self.chip.as_mut()
    }

    /// The first fault of the chip (it then stands still), if any.
    pub fn fault(&self) -> Option<&str> {
        self.fault.as_deref()
    }

    /// Control steps run.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The chip's readings of `raw` with the buttons held this step.
    fn readings(&mut self, raw: &Raw, advice: Option<FollowAction>) -> (Readings, Option<Payload>) {
        let (mut r, heard) = self.q.readings(raw);
        match self.teaching {
            Teaching::Remote => r.buttons = advice_button(advice),
            Teaching::Link { sent, .. } if sent != advice => {
                self.request(Message::Advise {
                    action: advice,
                    hold_ms: 0,
                });
                if let Teaching::Link { sent, .. } = &mut self.teaching {
                    *sent = advice;
                }
            }
            Teaching::Link { .. } => {}
        }
        if let Some((b, n)) = self.press {
            r.buttons |= b;
            self.press = (n > 1).then_some((b, n - 1));
        }
        (r, heard)
    }
}

impl Clone for ChipController {
    /// A fresh chip of the same kind with the same EEPROM (a simulated chip's state cannot be
    /// copied mid-run; the copy boots with the tables last saved). A chip that cannot be
    /// copied leaves a copy that stands still and says why ([`ChipController::fault`]).
    fn clone(&self) -> Self {
        let (chip, fault): (Box<dyn Chip>, _) = match self.chip.fresh() {
            Ok(c) => (c, self.fault.clone()),
            Err(e) => (
                Box::new(HostChip::<ChaserBrain>::new(MemEeprom::erased())),
                Some(format!("the chip could not be copied: {e:#}")),
            ),
        };
        let mut c = Self {
            chip,
            q: self.q,
            press: None,
            wanted: None,
            mode: Mode::TEST,
            avoid: self.avoid,
            follow: self.follow,
            fault,
            steps: 0,
            teaching: match self.teaching {
                Teaching::Remote => Teaching::Remote,
                Teaching::Link { .. } => Teaching::Link { sent: None },
            },
            jumps: self.jumps,
            seq: 0,
        };
        c.refresh();
        c
    }
}

impl ExternalController for ChipController {
    fn control_step(&mut self, input: ControlInput<'_>) -> Output {
        let (r, heard) = self.readings(input.raw, input.advice);
        self.steps += 1;
        if self.fault.is_some() {
            return idle();
        }
        match self.chip.step(&r, heard) {
            Ok(out) => {
                self.refresh();
                if self.press.is_none() {
                    self.wanted = None;
                }
                out
            }
            Err(e) => {
                self.fault = Some(format!("{e:#}"));
                idle()
            }
        }
    }
    fn reset_episode(&mut self) {}
    fn interrupt(&mut self) {
        if self.jumps && self.fault.is_none() {
            self.request(Message::Jumped);
        }
    }
    fn mode(&self) -> Mode {
        self.wanted.unwrap_or(self.mode)
    }
    fn set_mode(&mut self, mode: Mode) {
        if matches!(self.teaching, Teaching::Link { .. }) {
            self.request(Message::SetMode(mode));
            self.mode = mode;
            return;
        }
        if mode == self.mode {
            // What the chip has already: a press for another mode not yet taken is dropped.
            self.press = None;
            self.wanted = None;
            return;
        }
        if self.wanted == Some(mode) {
            return;
        }
        let b = if mode.learn_avoid || mode.learn_follow {
            button::LEARN
        } else {
            button::TEST
        };
        self.press = Some((b, 2));
        self.wanted = Some(mode);
    }
    fn avoid_table(&self) -> &AvoidTable {
        &self.avoid
    }
    fn follow_table(&self) -> Option<&FollowTable> {
        Some(&self.follow)
    }
    fn load_tables(&mut self, avoid: AvoidTable, follow: Option<FollowTable>) {
        let f = follow.unwrap_or(self.follow);
        let img = TableImage::of(&avoid, &f);
        let mode = self.mode();
        if let Err(e) = self.chip.load(&img) {
            self.fault = Some(format!("{e:#}"));
        }
        self.avoid = avoid;
        self.follow = f;
        // A reset chip starts in test mode, with no advice: press the button again (or send
        // the request) for the mode it had.
        self.mode = Mode::TEST;
        if let Teaching::Link { sent, .. } = &mut self.teaching {
            *sent = None;
        }
        self.wanted = None;
        self.press = None;
        if mode != Mode::TEST {
            self.set_mode(mode);
        }
    }
    fn describe(&self) -> String {
        self.chip.describe()
    }
}

fn idle() -> Output {
    Output {
        motor: MotorCommand { left: 0, right: 0 },
        lights: Lights(0),
        payload: Payload::plain(cal::CHASER_ID),
        report: teachbots_brain::Report {
            behaviour: teachbots_brain::Behaviour::Avoid,
            state: 0,
            action: 0,
            advised: false,
            reward: None,
            captured: None,
        },
    }
}

#[cfg(test)]
mod tests;

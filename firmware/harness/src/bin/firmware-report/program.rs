//! The robot programs end to end on simavr: the chaser's and the target's, through every
//! request `teachbots robot` sends, the buttons, the IR mailbox, an EEPROM save and resets;
//! and the stack's high-water mark (SRAM painted before the first instruction).

use std::path::Path;

use anyhow::{Context, bail, ensure};
use teachbots_brain::{Behaviour, FollowAction, Lights, Mode};
use teachbots_link::wire::{
    Frame, Message, Receiver, RobotInfo, StateReport, TableImage, TableSource,
};
use teachbots_onboard::ir;
use teachbots_simavr::{Sim, elf};

use crate::{Board, PAINT};

/// What a program's run measured.
pub struct Run {
    /// The stack's high-water mark, bytes.
    pub stack: u32,
    /// The brain's steps in the program itself (`Brain::step`): how many, mean and most
    /// cycles (timer and UART interrupts taken meanwhile included).
    pub steps: (u64, u64, u64),
    /// The whole control steps, from the tick interrupt's entry to sleep (the ADC
    /// conversions, the buttons, the brain, the outputs, the UART and EEPROM work): how many,
    /// mean and most cycles.
    pub ticks: (u64, u64, u64),
}

/// A program on the simulator, with the addresses the test reads.
struct Program {
    sim: Sim,
    freq: u32,
    bss_end: u16,
    step: u16,
    ir: u16,
    learn: (char, u8),
}

impl Program {
    fn load(b: &Board, elf: &Path) -> anyhow::Result<Self> {
        let syms = elf::symbols(elf)?;
        let mut sim = Sim::load(b.mcu, elf, b.freq)?;
        if let Some(b) = std::env::var("TB_BAUD").ok().and_then(|v| v.parse().ok()) {
            sim.uart_baud(b);
        }
        // Paint the SRAM above the static data before the first instruction.
        let bss_end = elf::address(&syms, "__bss_end")?;
        let ramend = sim.ramend();
        sim.poke(bss_end, &vec![PAINT; usize::from(ramend - bss_end + 1)]);
        // Time the brain's step wherever the program calls it.
        let funcs = elf::functions(elf)?;
        let step_fn = funcs
            .iter()
            .find(|(_, n)| n.ends_with("as teachbots_onboard::brains::Brain>::step"))
            .context("no Brain::step in the program")?;
        sim.time_function(step_fn.0);
        // Time the whole control step: the tick interrupt's entry to sleep.
        let tick = elf::address(&syms, b.tick_vector)
            .with_context(|| format!("no tick interrupt {} in the program", b.tick_vector))?;
        let step_at = elf::address(&syms, "TEACHBOTS_STEP")?;
        sim.time_tick(u32::from(tick), step_at);
        // Released buttons and silent tone detectors read high (active low, pull-ups).
        let (inputs, learn): (&[(char, u8)], _) = if b.name == "atmega16" {
            (
                &[
                    ('A', 6),
                    ('A', 7),
                    ('B', 0),
                    ('B', 1),
                    ('B', 2),
                    ('C', 6),
                    ('C', 7),
                    ('D', 2),
                    ('D', 3),
                ],
                ('C', 6),
            )
        } else {
            (
                &[('B', 0), ('D', 2), ('D', 3), ('D', 4), ('D', 5), ('D', 7)],
                ('D', 7),
            )
        };
        for &(port, bit) in inputs {
            sim.pin(port, bit, true);
        }
        Ok(Self {
            sim,
            freq: b.freq,
            bss_end,
            step: elf::address(&syms, "TEACHBOTS_STEP")?,
            ir: elf::address(&syms, "TEACHBOTS_IR")?,
            learn,
        })
    }

    fn run_ms(&mut self, ms: u64) -> anyhow::Result<()> {
        self.sim
            .run(ms * u64::from(self.freq) / 1000)
            .map_err(|e| anyhow::anyhow!("program stopped: {e:?}"))
    }

    fn step_number(&self) -> u32 {
        u32::from_le_bytes(self.sim.peek(self.step, 4).try_into().expect("4 bytes"))
    }

    fn mailbox(&self) -> Vec<u8> {
        self.sim.peek(self.ir, ir::LEN as u16)
    }

    /// A payload heard: the receiver writes from and captive, then the flag.
    fn hear(&mut self, from: u8, captive: u8) {
        self.sim
            .poke(self.ir + ir::RX_FROM as u16, &[from, captive]);
        self.sim.poke(self.ir + ir::RX_FLAG as u16, &[1]);
    }

    /// One request over the UART; the reply.
    fn request(&mut self, seq: u8, msg: Message) -> anyhow::Result<Message> {
        self.sim.uart_send(Frame::new(seq, msg).encode().as_bytes());
        let mut rx = Receiver::new();
        for _ in 0..1000 {
            self.run_ms(1)?;
            for b in self.sim.uart_take() {
                match rx.push(b) {
                    Some(Ok(f)) if f.seq == seq => return Ok(f.msg),
                    Some(r) => eprintln!("program: unexpected {r:?} waiting for seq {seq}"),
                    None => {}
                }
            }
        }
        bail!("program: no reply to {msg:?} within 1 s")
    }

    fn hello(&mut self, seq: u8) -> anyhow::Result<RobotInfo> {
        match self.request(seq, Message::Hello { version: 1 })? {
            Message::HelloReply(i) => Ok(i),
            m => bail!("hello answered with {m:?}"),
        }
    }

    fn state(&mut self, seq: u8) -> anyhow::Result<StateReport> {
        match self.request(seq, Message::GetState)? {
            Message::State(s) => Ok(s),
            m => bail!("get-state answered with {m:?}"),
        }
    }

    fn tables(&mut self, seq: u8) -> anyhow::Result<TableImage> {
        match self.request(seq, Message::ReadTables)? {
            Message::Tables(t) => Ok(t),
            m => bail!("read-tables answered with {m:?}"),
        }
    }

    /// Press the learn button for 150 ms.
    fn press_learn(&mut self) -> anyhow::Result<()> {
        let (port, bit) = self.learn;
        self.sim.pin(port, bit, false);
        self.run_ms(150)?;
        self.sim.pin(port, bit, true);
        Ok(())
    }

    /// The ticks: 31.25 control steps a second.
    fn check_tick(&mut self) -> anyhow::Result<()> {
        self.run_ms(100)?;
        let s0 = self.step_number();
        self.run_ms(1000)?;
        let n = self.step_number() - s0;
        ensure!(
            (31..=32).contains(&n),
            "{n} control steps in 1 s, not 31.25 (32 ms each)"
        );
        Ok(())
    }

    /// Write the tables, read them back (`want`), refuse a reply type, let the save finish,
    /// reset: the tables come back; damage both records: the defaults, and hello says so.
    fn tables_survive(&mut self, img: TableImage, want: TableImage) -> anyhow::Result<()> {
        let w = self.request(20, Message::WriteTables(img))?;
        ensure!(
            matches!(w, Message::Ack { of: 6, .. }),
            "write-tables: {w:?}"
        );
        ensure!(self.tables(21)? == want, "read-tables gave other tables");
        let e = self.request(22, Message::Ack { of: 1, step: 0 })?;
        ensure!(matches!(e, Message::Error { .. }), "a reply type got {e:?}");
        // Let the EEPROM save finish (one byte per 32 ms step at most).
        self.run_ms(4000)?;
        self.sim.reset();
        self.run_ms(100)?;
        let i = self.hello(23)?;
        ensure!(
            i.tables == TableSource::Restored,
            "after a save and a reset: {:?}",
            i.tables
        );
        ensure!(
            self.tables(24)? == want,
            "the tables did not survive the reset"
        );
        let mut ee = self.sim.eeprom(0, 200);
        ee[10] ^= 0x01;
        ee[96 + 10] ^= 0x01;
        self.sim.set_eeprom(0, &ee);
        self.sim.reset();
        self.run_ms(100)?;
        let i = self.hello(25)?;
        ensure!(
            i.tables == TableSource::Corrupt,
            "damaged EEPROM gave {:?}",
            i.tables
        );
        Ok(())
    }

    /// The high-water mark: bytes written below the top of the SRAM (the paint), or the
    /// deepest the stack pointer went, whichever is more (a frame can reserve bytes it never
    /// writes).
    fn finish(&self, name: &str) -> Run {
        let ramend = self.sim.ramend();
        let painted = self.sim.peek(self.bss_end, ramend - self.bss_end + 1);
        let untouched = painted.iter().take_while(|&&v| v == PAINT).count();
        let peak = u32::from(ramend - self.bss_end + 1) - untouched as u32;
        let (min_sp, pc) = self.sim.min_sp();
        eprintln!(
            "{name}: stack: {peak} bytes painted over; deepest stack pointer {min_sp:#06x} ({} bytes) at pc {pc:#x}",
            ramend - min_sp
        );
        Run {
            stack: peak.max(u32::from(ramend - min_sp)),
            steps: self.sim.timed(),
            ticks: self.sim.ticked(),
        }
    }
}

/// A table image with every value in range.
fn pattern() -> TableImage {
    let mut img = TableImage::EMPTY;
    let (a, f) = (img.avoid.as_flattened_mut(), img.follow.as_flattened_mut());
    for (i, v) in a.iter_mut().chain(f.iter_mut()).enumerate() {
        *v = (i as u8).wrapping_mul(7) % 241;
    }
    img
}

/// ADC millivolts of a 10-bit reading (AVCC = AREF = 5 V).
fn mv(counts: u32) -> u32 {
    teachbots_simavr::pil::millivolts(counts.min(1023) as u16)
}

/// The target straight ahead as the receivers hear it: the receiver pair's two magnitudes
/// at `counts` (10-bit ADC counts), or with the tone detectors (`tones`) the middle one
/// firing and the averaged magnitude at `counts`.
fn ahead(p: &mut Program, b: &Board, tones: bool, counts: u32) {
    p.sim.adc(4, mv(counts));
    if !tones {
        p.sim.adc(5, mv(counts));
    } else if b.name == "atmega16" {
        // PB0–PB2, active low.
        p.sim.pin('B', 0, true);
        p.sim.pin('B', 1, false);
        p.sim.pin('B', 2, true);
    } else {
        // ATmega328P: A5–A7 through the ADC, firing below half scale.
        p.sim.adc(5, 5000);
        p.sim.adc(6, 0);
        p.sim.adc(7, 5000);
    }
}

/// The chaser's program end to end (`tones`: an image built with the tone detectors).
pub fn chaser(b: &Board, elf: &Path, tones: bool) -> anyhow::Result<Run> {
    let mut p = Program::load(b, elf)?;
    p.check_tick()?;
    let i = p.hello(1)?;
    ensure!(
        i.tables == TableSource::Blank,
        "a blank EEPROM gave {:?}",
        i.tables
    );
    ensure!(
        p.mailbox()[..2] == [i.robot_id, 0xFF],
        "the payload to transmit: {:?}",
        p.mailbox()
    );
    // A target straight ahead (both receivers, or the middle tone detector), the learn
    // button pressed, then advice.
    for ch in 0..4 {
        p.sim.adc(ch, 300);
    }
    ahead(&mut p, b, tones, 450);
    p.press_learn()?;
    let s = p.state(2)?;
    ensure!(
        s.mode.learn_follow,
        "the learn button did not set learning mode: {s:?}"
    );
    let advise = Message::Advise {
        action: Some(FollowAction::Forward),
        hold_ms: 0,
    };
    let a = p.request(3, advise)?;
    ensure!(matches!(a, Message::Ack { of: 3, .. }), "advise: {a:?}");
    for k in 0..40_u32 {
        // Sweep the target across the front so the follow state changes.
        let v = 1200 + (k % 8) * 300;
        p.sim.adc(4, v);
        p.sim.adc(5, 4200 - v);
        p.run_ms(32)?;
    }
    let set = p.request(4, Message::SetMode(Mode::TEST))?;
    ensure!(
        matches!(set, Message::Ack { of: 2, .. }),
        "set-mode: {set:?}"
    );
    // The target 25 cm straight ahead (K = 32 400: 52 counts each; with the tone detectors
    // the middle one and a magnitude of 300 counts, between too far and too close): the goal
    // state, held for the capture time (2 s): captured, the capture light on, and the
    // payload names it.
    let goal = if tones { 300 } else { 52 };
    ahead(&mut p, b, tones, goal);
    p.run_ms(2500)?;
    let s = p.state(5)?;
    ensure!(
        s.lights.is_on(Lights::CAPTURE),
        "no capture after 2.5 s in the goal state: {s:?}"
    );
    ensure!(
        p.mailbox()[..2] == [i.robot_id, 4],
        "the payload after the capture: {:?}",
        p.mailbox()
    );
    let img = pattern();
    p.tables_survive(img, img)?;
    // Fresh from the reset: the target in view again, and its payload says it was captured
    // (by another chaser): this chaser leaves it alone (avoids) and takes the payload.
    ahead(&mut p, b, tones, goal);
    p.run_ms(200)?;
    ensure!(
        p.state(30)?.behaviour == Behaviour::Follow,
        "the target is not followed"
    );
    p.hear(4, 4);
    p.run_ms(100)?;
    let s = p.state(31)?;
    ensure!(
        s.behaviour == Behaviour::Avoid,
        "a captured target still followed: {s:?}"
    );
    ensure!(
        p.mailbox()[ir::RX_FLAG] == 0,
        "the heard payload was not taken"
    );
    Ok(p.finish(b.name))
}

/// The target's program end to end.
pub fn target(b: &Board, elf: &Path) -> anyhow::Result<Run> {
    let mut p = Program::load(b, elf)?;
    p.check_tick()?;
    let i = p.hello(1)?;
    ensure!(
        (i.robot_id, i.tables) == (4, TableSource::Blank),
        "the target's hello: {i:?}"
    );
    ensure!(
        p.mailbox()[..2] == [4, 0xFF],
        "the payload to transmit: {:?}",
        p.mailbox()
    );
    // An obstacle ahead, the learn button: the avoidance table learns.
    for (ch, v) in [(0, 3000), (1, 3000), (2, 300), (3, 300)] {
        p.sim.adc(ch, v);
    }
    p.press_learn()?;
    let s = p.state(2)?;
    ensure!(
        s.mode.learn_avoid && s.behaviour == Behaviour::Avoid,
        "learn: {s:?}"
    );
    p.run_ms(500)?;
    // A target keeps no follow table: it reads back as zeros.
    let img = pattern();
    let want = TableImage {
        follow: TableImage::EMPTY.follow,
        ..img
    };
    p.tables_survive(img, want)?;
    // A chaser (ID 0) names it as its captive: it stops, lights its capture light and
    // transmits its own ID as captive, so other chasers leave it alone.
    p.run_ms(100)?;
    p.hear(0, 4);
    p.run_ms(100)?;
    let s = p.state(30)?;
    ensure!(
        s.behaviour == Behaviour::Captured && s.motor.left == 0 && s.motor.right == 0,
        "captured: {s:?}"
    );
    ensure!(s.lights.is_on(Lights::CAPTURE), "no capture light: {s:?}");
    ensure!(
        p.mailbox()[..3] == [4, 4, 0],
        "the captured target's mailbox: {:?}",
        p.mailbox()
    );
    Ok(p.finish(&format!("{} target", b.name)))
}

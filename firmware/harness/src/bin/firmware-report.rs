//! `firmware-report`: everything the firmware claims, measured on simavr.
//!
//! For each board: flash and static RAM (avr-size), the stack's high-water mark (SRAM painted
//! before reset, the robot program run through every protocol message, learning, button
//! presses and an EEPROM save), the protocol and the EEPROM records end to end, and — on the
//! probe image — the differential test against the host brain with the cycles per control
//! step. `--json` prints the JSON array; `--check` fails (exit 1) naming every figure
//! past its bar.
//!
//! Usage: `firmware-report [--json] [--check] [--steps N] [--seed S] [--dir firmware/target]
//! [--boards atmega16,atmega328p] [--profile CASE]`

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail, ensure};
use serde_json::json;
use teachbots_brain::Mode;
use teachbots_firmware::probe::{MAX_COMMAND, OUTPUT_LEN, Probe};
use teachbots_link::wire::{Frame, Message, Receiver, TableImage, TableSource};
use teachbots_simavr::{Sim, elf};

/// A board: its simavr cores, clock and budget.
struct Board {
    name: &'static str,
    /// The simavr core of the robot program and of the probe.
    mcu: &'static str,
    freq: u32,
    /// Bar: static RAM + stack peak.
    ram_bar: u32,
    /// The chip's own SRAM.
    sram: u32,
    /// Bar: flash.
    flash_bar: u32,
    /// Goal: flash.
    flash_goal: u32,
}

const BOARDS: [Board; 2] = [
    Board {
        name: "atmega16",
        mcu: "atmega16",
        freq: 8_000_000,
        ram_bar: 512,
        sram: 1_024,
        flash_bar: 16_384,
        flash_goal: 8_192,
    },
    Board {
        name: "atmega328p",
        mcu: "atmega328p",
        freq: 16_000_000,
        ram_bar: 2_048,
        sram: 2_048,
        flash_bar: 32_768,
        flash_goal: 32_768,
    },
];

/// Bar and goal for the cycles of one control step.
const CYCLES_BAR: u64 = 8_000;
const CYCLES_GOAL: u64 = 3_000;
const PAINT: u8 = 0xA5;

struct Args {
    json: bool,
    check: bool,
    steps: u32,
    seed: u64,
    dir: PathBuf,
    boards: Vec<String>,
    /// Profile the brain steps of this case (cycles per function).
    profile: Option<String>,
}

fn args() -> anyhow::Result<Args> {
    let mut a = Args {
        json: false,
        check: false,
        steps: 12_000,
        seed: 0,
        dir: PathBuf::from("firmware/target"),
        boards: BOARDS.iter().map(|b| b.name.to_string()).collect(),
        profile: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(x) = it.next() {
        let mut val = |n: &str| it.next().with_context(|| format!("{n} needs a value"));
        match x.as_str() {
            "--json" => a.json = true,
            "--check" => a.check = true,
            "--steps" => a.steps = val("--steps")?.parse().context("--steps")?,
            "--seed" => a.seed = val("--seed")?.parse().context("--seed")?,
            "--dir" => a.dir = PathBuf::from(val("--dir")?),
            "--boards" => a.boards = val("--boards")?.split(',').map(String::from).collect(),
            "--profile" => a.profile = Some(val("--profile")?),
            _ => bail!("unknown argument {x} (see the source's header for the usage)"),
        }
    }
    if a.seed == 0 {
        a.seed = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)?
            .as_nanos() as u64
            | 1;
    }
    Ok(a)
}

/// xorshift64*: the test's input generator (seeded, so a failure reproduces).
struct Gen(u64);

impl Gen {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn chance(&mut self, percent: u64) -> bool {
        self.below(100) < percent
    }
}

/// Builds probe commands.
fn be32(v: u32, c: &mut Vec<u8>) {
    c.extend_from_slice(&v.to_be_bytes());
}

/// A random raw reading: distances near and away from the thresholds; up to three IR
/// channels, mostly a target located by geometry (so every follow state comes up), sometimes
/// noise, other robots and capture payloads.
fn raw(g: &mut Gen, tones: bool, goal: bool, plain: bool, c: &mut Vec<u8>) {
    for _ in 0..4 {
        let d = match g.below(4) {
            0 => g.below(256),
            1 => 80 + g.below(50),
            _ => g.below(60),
        };
        c.push(if goal { 0 } else { d as u8 });
    }
    let n = if goal || plain {
        u64::from(!plain || g.chance(90))
    } else {
        g.below(4)
    };
    c.push(n as u8);
    for i in 0..n {
        let carrier = if plain {
            4
        } else if i == 0 || g.chance(50) {
            4 + g.below(4)
        } else {
            g.below(16)
        } as u8;
        c.push(carrier);
        let (dist, phi) = if goal {
            (25.0, std::f64::consts::FRAC_PI_2)
        } else {
            (
                3.0 + g.below(2500) as f64 / 10.0,
                g.below(3142) as f64 / 1000.0,
            )
        };
        let k = f64::from(1_u32 << 26);
        let (x, y) = (dist * phi.cos(), dist * phi.sin());
        let l1 = (x - 3.0).powi(2) + y * y;
        let l2 = (x + 3.0).powi(2) + y * y;
        let mut s = if tones {
            let mid = dist * dist;
            [k / l1 * 0.8, k / mid, k / l2 * 0.8]
        } else {
            [k / l1, k / l2, 0.0]
        }
        .map(|v| v.round() as u32);
        match g.below(20) {
            _ if plain => {}
            0 => s[g.below(3) as usize] = 0,
            1 => s = [g.next() as u32, g.next() as u32, g.next() as u32],
            _ => {}
        }
        for v in s {
            be32(v, c);
        }
        let has = goal || g.chance(70);
        c.push(u8::from(has));
        c.push(carrier);
        c.push(if !goal && g.chance(5) {
            4 + g.below(4) as u8
        } else {
            0xFF
        });
    }
}

#[derive(Default)]
struct Stats {
    steps: u32,
    mismatches: u32,
    cycles: BTreeMap<&'static str, Vec<u64>>,
    captures: u32,
}

/// The probe on the simulator.
struct AvrProbe {
    sim: Sim,
    status: u16,
    input: u16,
    output: u16,
    out_len: u16,
    bss_end: u16,
}

impl AvrProbe {
    fn new(mcu: &str, elf: &Path, freq: u32) -> anyhow::Result<Self> {
        let syms = elf::symbols(elf)?;
        let mut sim = Sim::load(mcu, elf, freq)?;
        let status = elf::address(&syms, "PROBE_STATUS")?;
        let bss_end = elf::address(&syms, "__bss_end")?;
        let ramend = sim.ramend();
        sim.poke(bss_end, &vec![PAINT; usize::from(ramend - bss_end + 1)]);
        sim.run(10_000)
            .map_err(|e| anyhow::anyhow!("probe start: {e:?}"))?;
        Ok(Self {
            sim,
            status,
            input: elf::address(&syms, "PROBE_IN")?,
            output: elf::address(&syms, "PROBE_OUT")?,
            out_len: elf::address(&syms, "PROBE_OUT_LEN")?,
            bss_end,
        })
    }

    /// The stack's high-water mark and the room left between it and the static data; an
    /// error if the stack ran into the static data (the answers would not be trusted).
    fn stack(&self) -> anyhow::Result<(u32, u32)> {
        let ramend = self.sim.ramend();
        let painted = self.sim.peek(self.bss_end, ramend - self.bss_end + 1);
        let free = painted.iter().take_while(|&&v| v == PAINT).count() as u32;
        let (min_sp, _) = self.sim.min_sp();
        ensure!(
            free > 0 && min_sp > self.bss_end,
            "the probe's stack ran into its static data (stack pointer {min_sp:#06x}, static data up to {:#06x})",
            self.bss_end
        );
        Ok((u32::from(ramend - self.bss_end + 1) - free, free))
    }

    /// Run a command; the answer and the cycles of the brain step (if it ran one), profiled
    /// if `profile`.
    fn run(&mut self, cmd: &[u8], profile: bool) -> anyhow::Result<(Vec<u8>, Option<u64>)> {
        ensure!(
            cmd.len() <= MAX_COMMAND,
            "a probe command of {} bytes (the image's buffer holds {MAX_COMMAND})",
            cmd.len()
        );
        self.sim.poke(self.input, cmd);
        self.sim.poke(self.status, &[1]);
        let stop = |e| anyhow::anyhow!("probe: {e:?} running command {}", cmd[0]);
        let mut step = None;
        if matches!(cmd[0], 4 | 5) {
            self.sim
                .run_until(self.status, 2, 2_000_000)
                .map_err(stop)?;
            let c0 = self.sim.cycle();
            self.sim.profile(profile);
            self.sim
                .run_until(self.status, 1, 2_000_000)
                .map_err(stop)?;
            self.sim.profile(false);
            step = Some(self.sim.cycle() - c0);
        }
        self.sim
            .run_until(self.status, 3, 2_000_000)
            .map_err(stop)?;
        let n = self.sim.peek(self.out_len, 1)[0];
        Ok((self.sim.peek(self.output, u16::from(n)), step))
    }
}

/// The differential test: the same commands through the host's probe and the AVR's.
fn differential(
    b: &Board,
    elf: &Path,
    steps: u32,
    seed: u64,
    profile: Option<&str>,
) -> anyhow::Result<Stats> {
    let mut avr = AvrProbe::new(b.mcu, elf, b.freq)?;
    let mut host = Probe::new();
    let mut g = Gen(seed);
    let mut st = Stats::default();
    let mut out = [0_u8; 256];
    let mut episode = 0_u32;
    let mut check = |cmd: &[u8], st: &mut Stats, what: &'static str| -> anyhow::Result<Vec<u8>> {
        let n = host.run(cmd, &mut out);
        let (got, cycles) = avr.run(cmd, profile == Some(what))?;
        if got != out[..n] {
            st.mismatches += 1;
            if st.mismatches <= 5 {
                eprintln!(
                    "MISMATCH ({what}, seed {seed}): command {cmd:02x?}\n  host {:02x?}\n  avr  {got:02x?}",
                    &out[..n]
                );
            }
        }
        if let Some(c) = cycles {
            st.cycles.entry(what).or_default().push(c);
        }
        Ok(got)
    };
    while st.steps < steps {
        episode += 1;
        // Every third episode is the robot's own case, timed for the cycle figures: the default
        // configuration (receiver pair), one target located by geometry. The others draw the
        // configuration, the sensor model and harsher inputs (up to three carriers, garbage
        // strengths) at random.
        let plain = episode % 3 == 0;
        let tones = !plain && episode % 2 == 0;
        let mut cfg = if plain {
            0
        } else {
            g.below(64) as u8 & !1 | u8::from(tones)
        };
        if episode % 4 == 0 {
            cfg &= !16; // captures on
        }
        let mut c = vec![1, g.below(4) as u8, 4 + g.below(4) as u8];
        be32(g.next() as u32 | 1, &mut c);
        c.push(cfg);
        check(&c, &mut st, "reset")?;
        if g.chance(50) {
            let mut c = vec![2];
            c.extend((0..84).map(|_| g.below(241) as u8));
            check(&c, &mut st, "load")?;
        }
        let learning = g.chance(60);
        let cmode = if learning { 2 | g.below(2) as u8 } else { 0 };
        check(&[3, cmode, g.below(2) as u8], &mut st, "mode")?;
        let mut advice = 0xFF_u8;
        let goal_run = episode % 4 == 0;
        for t in 0..200_u32 {
            let now = (st.steps + t).wrapping_mul(32);
            let is_target = g.chance(25);
            let goal = goal_run && t < 120;
            let mut c = vec![if is_target { 5 } else { 4 }];
            be32(now, &mut c);
            if !is_target {
                if g.chance(10) {
                    advice = if g.chance(30) { 0xFF } else { g.below(4) as u8 };
                }
                c.push(advice);
            }
            raw(&mut g, tones, goal, plain, &mut c);
            let what = match (is_target, cmode != 0, plain) {
                (true, _, true) => "target",
                (false, true, true) => "chaser_learning",
                (false, false, true) => "chaser_test",
                (true, _, false) => "random_target",
                (false, _, false) => "random_chaser",
            };
            let a = check(&c, &mut st, what)?;
            if !is_target && a.len() == OUTPUT_LEN && a[11] != 0xFF {
                st.captures += 1;
            }
            st.steps += 1;
        }
        check(&[6], &mut st, "tables")?;
    }
    let (peak, free) = avr.stack()?;
    eprintln!(
        "{}: the probe's stack: {peak} bytes at most, {free} bytes to spare",
        b.name
    );
    if let Some(case) = profile {
        let counts = avr.sim.profile_counts();
        let total: u64 = counts.iter().sum();
        let n = st.cycles.get(case).map_or(0, Vec::len).max(1) as u64;
        eprintln!(
            "{}: profile of {case} ({n} steps, {} cycles a step):",
            b.name,
            total / n
        );
        for (c, f) in elf::profile(&elf::functions(elf)?, &counts).iter().take(25) {
            eprintln!(
                "  {:6} a step {:5.1} %  {f}",
                c / n,
                *c as f64 * 100.0 / total as f64
            );
        }
    }
    Ok(st)
}

/// One request to the robot program over its UART; the reply.
fn request(sim: &mut Sim, seq: u8, msg: Message) -> anyhow::Result<Message> {
    sim.uart_send(Frame::new(seq, msg).encode().as_bytes());
    let mut rx = Receiver::new();
    let ms = u64::from(sim_freq(sim)) / 1000;
    for _ in 0..1000 {
        sim.run(ms).map_err(|e| anyhow::anyhow!("robot: {e:?}"))?;
        for b in sim.uart_take() {
            match rx.push(b) {
                Some(Ok(f)) if f.seq == seq => return Ok(f.msg),
                Some(r) => eprintln!("robot: unexpected {r:?} waiting for seq {seq}"),
                None => {}
            }
        }
    }
    bail!("robot: no reply to {msg:?} within 1 s")
}

thread_local! {
    static FREQ: std::cell::Cell<u32> = const { std::cell::Cell::new(8_000_000) };
}
fn sim_freq(_: &Sim) -> u32 {
    FREQ.with(|f| f.get())
}

fn pattern() -> TableImage {
    let mut img = TableImage {
        avoid: [[0; 3]; 16],
        follow: [[0; 4]; 9],
    };
    for (i, v) in img
        .avoid
        .iter_mut()
        .flatten()
        .chain(img.follow.iter_mut().flatten())
        .enumerate()
    {
        *v = (i as u8 * 7) % 241;
    }
    img
}

/// The robot program end to end; the stack's high-water mark (bytes).
fn robot(b: &Board, elf: &Path) -> anyhow::Result<u32> {
    FREQ.with(|f| f.set(b.freq));
    let syms = elf::symbols(elf)?;
    let mut sim = Sim::load(b.mcu, elf, b.freq)?;
    if let Some(b) = std::env::var("TB_BAUD").ok().and_then(|v| v.parse().ok()) {
        sim.uart_baud(b);
    }
    // Paint the SRAM above the static data before the first instruction.
    let bss_end = elf::address(&syms, "__bss_end")?;
    let ramend = sim.ramend();
    sim.poke(bss_end, &vec![PAINT; usize::from(ramend - bss_end + 1)]);
    let ms = u64::from(b.freq) / 1000;
    let step = elf::address(&syms, "TEACHBOTS_STEP")?;
    // Released buttons and silent tone detectors read high (active low, pull-ups).
    let inputs: &[(char, u8)] = if b.name == "atmega16" {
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
        ]
    } else {
        &[('B', 0), ('D', 2), ('D', 3), ('D', 4), ('D', 5), ('D', 7)]
    };
    for &(port, bit) in inputs {
        sim.pin(port, bit, true);
    }
    // The control tick: the step number advances by 31.25 per second.
    let step_at = |sim: &Sim| u32::from_le_bytes(sim.peek(step, 4).try_into().expect("4 bytes"));
    sim.run(100 * ms)
        .map_err(|e| anyhow::anyhow!("robot: {e:?}"))?;
    let s0 = step_at(&sim);
    sim.run(1000 * ms)
        .map_err(|e| anyhow::anyhow!("robot: {e:?}"))?;
    let s1 = step_at(&sim);
    ensure!(
        (31..=32).contains(&(s1 - s0)),
        "robot: {} control steps in 1 s, not 31.25 (32 ms each)",
        s1 - s0
    );
    let info = |m: Message| match m {
        Message::HelloReply(i) => Ok(i),
        m => Err(anyhow::anyhow!("hello answered with {m:?}")),
    };
    let i = info(request(&mut sim, 1, Message::Hello { version: 1 })?)?;
    ensure!(
        i.tables == TableSource::Blank,
        "a blank EEPROM gave {:?}",
        i.tables
    );
    // A target straight ahead (both receivers), the learn button pressed, then advice.
    for (ch, mv) in [(0, 300), (1, 300), (2, 300), (3, 300), (4, 2200), (5, 2200)] {
        sim.adc(ch, mv);
    }
    let (learn_port, learn_bit) = if b.name == "atmega16" {
        ('C', 6)
    } else {
        ('D', 7)
    };
    sim.pin(learn_port, learn_bit, false);
    sim.run(150 * ms)
        .map_err(|e| anyhow::anyhow!("robot: {e:?}"))?;
    sim.pin(learn_port, learn_bit, true);
    let s = match request(&mut sim, 2, Message::GetState)? {
        Message::State(s) => s,
        m => bail!("get-state answered with {m:?}"),
    };
    ensure!(
        s.mode.learn_follow,
        "the learn button did not set learning mode: {s:?}"
    );
    let advise = Message::Advise {
        action: Some(teachbots_brain::FollowAction::Forward),
        hold_ms: 0,
    };
    let a = request(&mut sim, 3, advise)?;
    ensure!(matches!(a, Message::Ack { of: 3, .. }), "advise: {a:?}");
    for k in 0..40_u32 {
        // Sweep the target across the front so the follow state changes.
        let mv = 1200 + (k % 8) * 300;
        sim.adc(4, mv);
        sim.adc(5, 4200 - mv);
        sim.run(32 * ms)
            .map_err(|e| anyhow::anyhow!("robot: {e:?}"))?;
    }
    let set = request(&mut sim, 4, Message::SetMode(Mode::TEST))?;
    ensure!(
        matches!(set, Message::Ack { of: 2, .. }),
        "set-mode: {set:?}"
    );
    let img = pattern();
    let w = request(&mut sim, 5, Message::WriteTables(img))?;
    ensure!(
        matches!(w, Message::Ack { of: 6, .. }),
        "write-tables: {w:?}"
    );
    match request(&mut sim, 6, Message::ReadTables)? {
        Message::Tables(t) => ensure!(t == img, "read-tables gave other tables"),
        m => bail!("read-tables answered with {m:?}"),
    }
    // A refused frame: a reply type sent to the robot.
    let e = request(&mut sim, 7, Message::Ack { of: 1, step: 0 })?;
    ensure!(matches!(e, Message::Error { .. }), "a reply type got {e:?}");
    // Let the EEPROM save finish (one byte per 32 ms step at most).
    sim.run(4000 * ms)
        .map_err(|e| anyhow::anyhow!("robot: {e:?}"))?;
    let painted = sim.peek(bss_end, ramend - bss_end + 1);
    let untouched = painted.iter().take_while(|&&v| v == PAINT).count();
    let peak = u32::from(ramend - bss_end + 1) - untouched as u32;
    let (min_sp, pc) = sim.min_sp();
    eprintln!(
        "{}: stack: {peak} bytes painted over; deepest stack pointer {min_sp:#06x} ({} bytes) at pc {pc:#x}",
        b.name,
        ramend - min_sp
    );
    // After a reset the tables come back from the EEPROM.
    sim.reset();
    sim.run(100 * ms)
        .map_err(|e| anyhow::anyhow!("robot: {e:?}"))?;
    let i = info(request(&mut sim, 8, Message::Hello { version: 1 })?)?;
    ensure!(
        i.tables == TableSource::Restored,
        "after a save and a reset: {:?}",
        i.tables
    );
    match request(&mut sim, 9, Message::ReadTables)? {
        Message::Tables(t) => ensure!(t == img, "the tables did not survive the reset"),
        m => bail!("read-tables answered with {m:?}"),
    }
    // Damage both records: the defaults load and hello says so.
    let mut ee = sim.eeprom(0, 200);
    ee[10] ^= 0x01;
    ee[96 + 10] ^= 0x01;
    sim.set_eeprom(0, &ee);
    sim.reset();
    sim.run(100 * ms)
        .map_err(|e| anyhow::anyhow!("robot: {e:?}"))?;
    let i = info(request(&mut sim, 10, Message::Hello { version: 1 })?)?;
    ensure!(
        i.tables == TableSource::Corrupt,
        "damaged EEPROM gave {:?}",
        i.tables
    );
    // The high-water mark: bytes written below the top of the SRAM (the paint), or the
    // deepest the stack pointer went, whichever is more (a frame can reserve bytes it never
    // writes).
    Ok(peak.max(u32::from(ramend - min_sp)))
}

fn stats(v: &[u64]) -> (u64, u64) {
    let mean = v
        .iter()
        .sum::<u64>()
        .checked_div(v.len() as u64)
        .unwrap_or(0);
    (mean, v.iter().copied().max().unwrap_or(0))
}

fn main() -> anyhow::Result<()> {
    let a = args()?;
    let mut rows = Vec::new();
    let mut failures = Vec::new();
    eprintln!(
        "differential test seed {} (rerun with --seed {})",
        a.seed, a.seed
    );
    for name in &a.boards {
        let b = BOARDS
            .iter()
            .find(|b| b.name == name)
            .with_context(|| format!("unknown board {name}"))?;
        let robot_elf = a.dir.join(format!("{name}.elf"));
        let probe_elf = a.dir.join(format!("{name}-probe.elf"));
        for p in [&robot_elf, &probe_elf] {
            ensure!(
                p.exists(),
                "{} is missing: run scripts/firmware build",
                p.display()
            );
        }
        let (text, data, bss) = elf::sizes(&robot_elf)?;
        let flash = text + data;
        let ram = data + bss;
        let stack = robot(b, &robot_elf).with_context(|| format!("{name}: robot program"))?;
        let d = differential(b, &probe_elf, a.steps, a.seed, a.profile.as_deref())
            .with_context(|| format!("{name}: differential test"))?;
        let mut means = serde_json::Map::new();
        let mut maxes = serde_json::Map::new();
        for case in ["chaser_learning", "chaser_test", "target"] {
            let (mean, max) = stats(d.cycles.get(case).map_or(&[][..], |v| &v[..]));
            means.insert(case.into(), json!(mean));
            maxes.insert(case.into(), json!(max));
            if max > CYCLES_BAR {
                failures.push(format!(
                    "{name}: cycles_max.{case} = {max} > {CYCLES_BAR} (bar)"
                ));
            }
            if !a.json {
                println!(
                    "{name}: {case}: {} steps, cycles mean {mean}, max {max} (bar {CYCLES_BAR}, goal {CYCLES_GOAL})",
                    d.cycles.get(case).map_or(0, Vec::len)
                );
            }
        }
        if !a.json {
            for case in ["random_chaser", "random_target"] {
                let v = d.cycles.get(case).map_or(&[][..], |v| &v[..]);
                let (mean, max) = stats(v);
                println!(
                    "{name}: {case} (random configurations and inputs, not timed against the bar): {} steps, cycles mean {mean}, max {max}",
                    v.len()
                );
            }
        }
        if flash > b.flash_bar {
            failures.push(format!(
                "{name}: flash_bytes = {flash} > {} (bar)",
                b.flash_bar
            ));
        }
        if ram + stack > b.ram_bar {
            failures.push(format!(
                "{name}: ram_static_bytes + stack_peak_bytes = {ram} + {stack} = {} > {} (bar)",
                ram + stack,
                b.ram_bar
            ));
        }
        if ram + stack > b.sram {
            failures.push(format!(
                "{name}: ram_static_bytes + stack_peak_bytes = {} > {} (the chip's SRAM)",
                ram + stack,
                b.sram
            ));
        }
        if d.mismatches > 0 {
            failures.push(format!(
                "{name}: diff_mismatches = {} (seed {})",
                d.mismatches, a.seed
            ));
        }
        if d.steps < 10_000 {
            failures.push(format!("{name}: diff_steps = {} < 10000", d.steps));
        }
        if !a.json {
            println!(
                "{name}: flash {flash} B (bar {}, goal {}: margin {}), static RAM {ram} B, stack peak {stack} B, RAM in use {} of {} B",
                b.flash_bar,
                b.flash_goal,
                i64::from(b.flash_goal) - i64::from(flash),
                ram + stack,
                b.ram_bar
            );
            println!(
                "{name}: differential test: {} steps, {} mismatches, {} captures",
                d.steps, d.mismatches, d.captures
            );
            println!("{name}: largest symbols of the robot program (avr-nm --size-sort):");
            for (size, ty, sym) in elf::largest(&robot_elf, 15)? {
                println!("  {size:6} {ty} {sym}");
            }
        }
        rows.push(json!({
            "board": name,
            "flash_bytes": flash,
            "ram_static_bytes": ram,
            "stack_peak_bytes": stack,
            "cycles_mean": means,
            "cycles_max": maxes,
            "diff_steps": d.steps,
            "diff_mismatches": d.mismatches,
        }));
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    }
    for f in &failures {
        eprintln!("BUDGET: {f}");
    }
    if a.check && !failures.is_empty() {
        std::process::exit(1);
    }
    Ok(())
}

//! The differential test: the same commands through the host's probe and the AVR's, every
//! answer compared byte for byte, and the cycles of each brain step on the AVR.
//!
//! Two images (`teachbots_onboard::probe`): the **robot** image runs the robot programs'
//! steps (the chaser's and the target's brain with the robot's configuration, from ADC counts
//! and heard payloads as the firmware converts them): its steps give the cycle figures of the
//! JSON. The **generic** image runs the brains with random configurations and harsher inputs
//! (up to three carriers, garbage strengths, both sensor models, the E5 switches).

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::ensure;
use teachbots_onboard::probe::{MAX_COMMAND, OUTPUT_LEN, Probe};
use teachbots_simavr::{Sim, elf};

use crate::{Board, PAINT};

/// xorshift64*: the test's input generator (seeded, so a failure reproduces).
pub struct Gen(pub u64);

impl Gen {
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    pub fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    pub fn chance(&mut self, percent: u64) -> bool {
        self.below(100) < percent
    }
}

fn be32(v: u32, c: &mut Vec<u8>) {
    c.extend_from_slice(&v.to_be_bytes());
}

fn be16(v: u16, c: &mut Vec<u8>) {
    c.extend_from_slice(&v.to_be_bytes());
}

/// Distance sensor bytes: anywhere, near the thresholds (90, 120), or clear.
fn distances(g: &mut Gen, goal: bool, c: &mut Vec<u8>) {
    for _ in 0..4 {
        let d = match g.below(4) {
            _ if goal => 0,
            0 => g.below(256),
            1 => 80 + g.below(50),
            _ => g.below(60),
        };
        c.push(d as u8);
    }
}

/// The receivers' strengths `K / L²` of a transmitter at `dist` and angle `phi` (from the
/// receiver axis, towards receiver 1 on the left); receivers at ±3.
fn geometry(k: f64, dist: f64, phi: f64, tones: bool) -> [f64; 3] {
    let (x, y) = (dist * phi.cos(), dist * phi.sin());
    let l1 = (x - 3.0).powi(2) + y * y;
    let l2 = (x + 3.0).powi(2) + y * y;
    if tones {
        [k / l1 * 0.8, k / (dist * dist), k / l2 * 0.8]
    } else {
        [k / l1, k / l2, 0.0]
    }
}

/// The largest strength a sensor can give: `K / L²` with `K ≤ K_MAX` and `L ≥ 1` unit.
const SENSOR_MAX: u32 = teachbots_brain::locator::K_MAX;

/// A random reading for the generic image: up to three IR channels, mostly a target located
/// by geometry (so every follow state comes up), sometimes noise, strengths in the 10-bit
/// range of the robot's ADC, other robots and capture payloads. True if it holds a strength
/// no sensor can give (garbage, above [`SENSOR_MAX`]).
fn generic_raw(g: &mut Gen, tones: bool, goal: bool, c: &mut Vec<u8>) -> bool {
    let mut garbage = false;
    distances(g, goal, c);
    let n = if goal { 1 } else { g.below(4) };
    c.push(n as u8);
    for i in 0..n {
        let carrier = if i == 0 || g.chance(50) {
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
        let mut s = geometry(f64::from(1_u32 << 26), dist, phi, tones).map(|v| v.round() as u32);
        match g.below(20) {
            _ if goal => {}
            0 => s[g.below(3) as usize] = 0,
            1 => s = [g.next() as u32, g.next() as u32, g.next() as u32],
            2 => s = [0, 1, 2].map(|_| g.below(1024) as u32),
            _ => {}
        }
        for v in s {
            garbage |= v > SENSOR_MAX;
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
    garbage
}

/// The robot's calibration of the receiver pair (`cal::PAIR.k`, ADC counts · cm²).
const ROBOT_K: f64 = 32_400.0;

/// A reading as the chaser program takes it: distance bytes, the two 10-bit magnitudes of
/// the receiver pair (geometry at the robot's `K` with noise, silence, any 10-bit values, the
/// ADC's extremes), the tone detector bits, and the IR mailbox's heard payload (none, a
/// captured target, another chaser's captive, noise). With the tone detectors (`tones`) the
/// first magnitude is the averaged one, and the goal is the middle detector alone at a
/// magnitude inside the distance band (`cal::TONES`: too far at 150, too close at 600).
fn robot_readings(g: &mut Gen, goal: bool, tones: bool, c: &mut Vec<u8>) {
    distances(g, goal, c);
    if tones && goal {
        be16(300 + g.below(200) as u16, c);
        be16(0, c);
        c.push(0b010);
        payload(g, goal, c);
        return;
    }
    let m = if goal {
        geometry(ROBOT_K, 25.0, std::f64::consts::FRAC_PI_2, false)
    } else {
        match g.below(10) {
            0 => [0.0; 3],
            1 => [0, 1, 2].map(|_| g.below(1024) as f64),
            2 => [
                [1023.0, 1023.0, 0.0],
                [0.0, 1023.0, 0.0],
                [1023.0, 7.0, 0.0],
            ][g.below(3) as usize],
            _ => {
                let dist = 3.0 + g.below(1500) as f64 / 10.0;
                let phi = g.below(3142) as f64 / 1000.0;
                let mut s = geometry(ROBOT_K, dist, phi, false);
                for v in s.iter_mut() {
                    *v += g.below(5) as f64 - 2.0;
                }
                s
            }
        }
    };
    for v in &m[..2] {
        be16(v.round().clamp(0.0, 1023.0) as u16, c);
    }
    c.push(g.below(8) as u8);
    payload(g, goal, c);
}

/// The IR mailbox's heard payload: mostly none.
fn payload(g: &mut Gen, goal: bool, c: &mut Vec<u8>) {
    let p: [u8; 3] = match g.below(40) {
        _ if goal => [0, 0xFF, 0xFF],
        0 => [1, 4, 4],
        1 => [1, 4, 0xFF],
        2 => [1, 1, 4],
        3 => [1, 0, 4],
        4 => [1, g.below(20) as u8, g.below(256) as u8],
        _ => [0, 0xFF, 0xFF],
    };
    c.extend_from_slice(&p);
}

#[derive(Default)]
pub struct Stats {
    pub steps: u32,
    pub mismatches: u32,
    pub cycles: BTreeMap<&'static str, Vec<u64>>,
    pub captures: u32,
    /// The probe images' stack peaks and the bytes to spare.
    pub stacks: Vec<(u32, u32)>,
}

/// A probe image on the simulator.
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
        if matches!(cmd[0], 4 | 5 | 7 | 8 | 9) {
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

/// One image against the host's probe.
struct Pair<const ROBOT: bool> {
    avr: AvrProbe,
    host: Probe,
    seed: u64,
    profile: Option<String>,
    /// Profile only the slowest step of the case (`--profile CASE:max`): its cycles and
    /// counts.
    worst: Option<(u64, Vec<u64>)>,
}

impl<const ROBOT: bool> Pair<ROBOT> {
    fn check(&mut self, cmd: &[u8], st: &mut Stats, what: &'static str) -> anyhow::Result<Vec<u8>> {
        let mut out = [0_u8; 256];
        let n = self.host.run::<ROBOT>(cmd, &mut out);
        let case = self.profile.as_deref().map(|p| p.trim_end_matches(":max"));
        let profiled = case == Some(what);
        let only_worst = self.profile.as_deref().is_some_and(|p| p.ends_with(":max"));
        if profiled && only_worst {
            self.avr.sim.profile_clear();
        }
        let (got, cycles) = self.avr.run(cmd, profiled)?;
        if let (true, true, Some(c)) = (profiled, only_worst, cycles)
            && self.worst.as_ref().is_none_or(|(w, _)| c > *w)
        {
            self.worst = Some((c, self.avr.sim.profile_counts()));
        }
        if got != out[..n] {
            st.mismatches += 1;
            if st.mismatches <= 5 {
                eprintln!(
                    "MISMATCH ({what}, seed {}): command {cmd:02x?}\n  host {:02x?}\n  avr  {got:02x?}",
                    self.seed,
                    &out[..n]
                );
            }
        }
        if let Some(c) = cycles {
            st.cycles.entry(what).or_default().push(c);
        }
        Ok(got)
    }

    /// An episode's start: reset with `cfg`, random or zero tables, the modes.
    fn start(
        &mut self,
        g: &mut Gen,
        st: &mut Stats,
        cfg: u8,
        learning: bool,
    ) -> anyhow::Result<()> {
        let mut c = vec![1, g.below(4) as u8, 4 + g.below(4) as u8];
        be32(g.next() as u32 | 1, &mut c);
        c.push(cfg);
        self.check(&c, st, "reset")?;
        if g.chance(50) {
            let mut c = vec![2];
            c.extend((0..84).map(|_| g.below(241) as u8));
            self.check(&c, st, "load")?;
        }
        let cmode = if learning { 2 | g.below(2) as u8 } else { 0 };
        self.check(&[3, cmode, g.below(2) as u8], st, "mode")?;
        Ok(())
    }

    fn print_profile(&self, b: &Board, elf: &Path, st: &Stats) -> anyhow::Result<()> {
        let Some(case) = self.profile.as_deref() else {
            return Ok(());
        };
        let (case, counts, n) = match &self.worst {
            Some((_, counts)) => (case, counts.clone(), 1),
            None => {
                let Some(n) = st.cycles.get(case).map(Vec::len).filter(|&n| n > 0) else {
                    return Ok(());
                };
                (case, self.avr.sim.profile_counts(), n)
            }
        };
        let total: u64 = counts.iter().sum();
        let n = n as u64;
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
        Ok(())
    }
}

/// Both images, `steps` control steps each, from one seed.
pub fn differential(
    b: &Board,
    dir: &Path,
    steps: u32,
    seed: u64,
    profile: Option<&str>,
) -> anyhow::Result<Stats> {
    let mut st = Stats::default();
    let mut g = Gen(seed);
    let elf = dir.join(format!("{}-probe-robot.elf", b.name));
    let mut robot = Pair::<true> {
        avr: AvrProbe::new(b.mcu, &elf, b.freq)?,
        host: Probe::new(),
        seed,
        profile: profile.map(String::from),
        worst: None,
    };
    robot_episodes(&mut robot, &mut g, &mut st, steps, false)?;
    st.stacks.push(robot.avr.stack()?);
    robot.print_profile(b, &elf, &st)?;
    // The same robot steps with the tone detectors, on the image built as the `tones` robot
    // program is (its command 9 is its command 7); the host runs the tone-detector step of
    // the same code with the tones build's configuration.
    let elf = dir.join(format!("{}-probe-robot-tones.elf", b.name));
    let mut tones = Pair::<true> {
        avr: AvrProbe::new(b.mcu, &elf, b.freq)?,
        host: Probe::new(),
        seed,
        profile: profile.map(String::from),
        worst: None,
    };
    robot_episodes(&mut tones, &mut g, &mut st, steps, true)?;
    st.stacks.push(tones.avr.stack()?);
    tones.print_profile(b, &elf, &st)?;
    let elf = dir.join(format!("{}-probe.elf", b.name));
    let mut generic = Pair::<false> {
        avr: AvrProbe::new(b.mcu, &elf, b.freq)?,
        host: Probe::new(),
        seed,
        profile: profile.map(String::from),
        worst: None,
    };
    generic_episodes(&mut generic, &mut g, &mut st, steps)?;
    st.stacks.push(generic.avr.stack()?);
    generic.print_profile(b, &elf, &st)?;
    Ok(st)
}

/// The robot programs' steps: a chaser (learning or test mode, the teacher's advice held and
/// changed) and now and then the target, on readings as the robot takes them; every fourth
/// episode holds the target in the goal state long enough to capture it.
fn robot_episodes(
    p: &mut Pair<true>,
    g: &mut Gen,
    st: &mut Stats,
    steps: u32,
    tones: bool,
) -> anyhow::Result<()> {
    let (mut done, mut episode) = (0, 0_u32);
    while done < steps {
        episode += 1;
        let learning = g.chance(60);
        p.start(g, st, 0, learning)?;
        let mut advice = 0xFF_u8;
        let goal_run = episode % 4 == 0;
        for t in 0..200_u32 {
            let now = (done + t).wrapping_mul(32);
            let is_target = g.chance(25);
            let goal = goal_run && t < 120;
            let mut c = vec![match (is_target, tones) {
                (true, _) => 8,
                (false, false) => 7,
                (false, true) => 9,
            }];
            be32(now, &mut c);
            if is_target {
                distances(g, goal, &mut c);
                payload(g, goal, &mut c);
            } else {
                if g.chance(10) {
                    advice = if g.chance(30) { 0xFF } else { g.below(4) as u8 };
                }
                c.push(advice);
                robot_readings(g, goal, tones, &mut c);
            }
            let what = match (is_target, learning, tones) {
                (true, _, _) => "target",
                (false, true, false) => "chaser_learning",
                (false, false, false) => "chaser_test",
                (false, true, true) => "chaser_tones_learning",
                (false, false, true) => "chaser_tones_test",
            };
            let a = p.check(&c, st, what)?;
            if !is_target && a.len() == OUTPUT_LEN && a[11] != 0xFF {
                st.captures += 1;
            }
        }
        done += 200;
        p.check(&[6], st, "tables")?;
    }
    st.steps += done;
    Ok(())
}

/// The brains with random configurations (both sensor models, the E5 switches) and harsher
/// inputs.
fn generic_episodes(
    p: &mut Pair<false>,
    g: &mut Gen,
    st: &mut Stats,
    steps: u32,
) -> anyhow::Result<()> {
    let (mut done, mut episode) = (0, 0_u32);
    while done < steps {
        episode += 1;
        let tones = episode % 2 == 0;
        let mut cfg = g.below(64) as u8 & !1 | u8::from(tones);
        if episode % 4 == 0 {
            cfg &= !16; // captures on
        }
        let learning = g.chance(60);
        p.start(g, st, cfg, learning)?;
        let mut advice = 0xFF_u8;
        let goal_run = episode % 4 == 0;
        for t in 0..200_u32 {
            let now = (done + t).wrapping_mul(32);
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
            let garbage = generic_raw(g, tones, goal, &mut c);
            let what = match (is_target, garbage) {
                (true, _) => "random_target",
                (false, false) => "random_chaser",
                (false, true) => "garbage_chaser",
            };
            let a = p.check(&c, st, what)?;
            if !is_target && a.len() == OUTPUT_LEN && a[11] != 0xFF {
                st.captures += 1;
            }
        }
        done += 200;
        p.check(&[6], st, "tables")?;
    }
    st.steps += done;
    Ok(())
}

//! The differential test of the whole robot program (`Robot`: debounce, advice expiry, the
//! EEPROM saver, the link's codec, and the brain), not only the brain: each chaser image
//! (`<board>.elf`, `<board>-tones.elf`) on simavr and the same program compiled for the host
//! ([`HostChip`]) are fed one seeded input stream, step by step — the ADC readings (distances,
//! magnitudes or tone bits), the buttons (held over several steps, the learn and test buttons
//! among them), link requests built with the link crate's codec and garbage bytes, the IR
//! payload heard, one tick a step — and must give the same outputs and hold the same state
//! on every step. Needs `scripts/firmware build` first (the images in firmware/target/).

use std::path::PathBuf;

#[path = "whole_robot/dwarf.rs"]
mod dwarf;

use teachbots_brain::{FollowAction, Mode, Payload, Q_MAX};
use teachbots_link::wire::{Frame, Message, PROTOCOL_VERSION, TableImage};
use teachbots_onboard::brains::{Brain, ChaserTones};
use teachbots_onboard::cal;
use teachbots_onboard::inputs::{Readings, button};
use teachbots_simavr::pil::{AvrChip, Chip, HostChip, MemEeprom};

/// Control steps per image.
const STEPS: u32 = 10_000;

/// Bytes sent to the UART between two control steps at most: at 9600 baud (a byte per
/// 1.04 ms) they arrive, and the program takes them, before the next 32 ms tick, so that the
/// host build may take them between the same two steps.
const CHUNK: usize = 16;

fn image(name: &str) -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../target")
        .join(name);
    assert!(
        p.exists(),
        "{} is missing: run scripts/firmware build",
        p.display()
    );
    p
}

/// A small seeded generator (splitmix64).
struct Gen(u64);

impl Gen {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `0..n`.
    fn below(&mut self, n: u32) -> u32 {
        (self.next() % u64::from(n.max(1))) as u32
    }
    fn byte(&mut self) -> u8 {
        self.next() as u8
    }
    fn chance(&mut self, percent: u32) -> bool {
        self.below(100) < percent
    }
}

/// One link request (with its sequence number), as the codec encodes it; now and then one
/// the robot must refuse (a wrong version, a value above `Q_MAX`).
fn request(g: &mut Gen, seq: u8) -> Vec<u8> {
    let msg = match g.below(7) {
        0 => Message::Hello {
            version: if g.chance(85) {
                PROTOCOL_VERSION
            } else {
                g.byte()
            },
        },
        1 => Message::Advise {
            action: FollowAction::ALL.get(g.below(5) as usize).copied(),
            hold_ms: match g.below(3) {
                0 => 0,
                _ => g.below(1500) as u16,
            },
        },
        2 => Message::SetMode(Mode {
            learn_avoid: g.chance(50),
            learn_follow: g.chance(60),
        }),
        3 => Message::ReadTables,
        4 => Message::GetState,
        5 => Message::Jumped,
        _ => {
            let mut img = TableImage::EMPTY;
            for b in img
                .avoid
                .as_flattened_mut()
                .iter_mut()
                .chain(img.follow.as_flattened_mut())
            {
                *b = g.below(u32::from(Q_MAX) + 1) as u8;
            }
            if g.chance(15) {
                let i = g.below(48) as usize;
                img.avoid.as_flattened_mut()[i] = Q_MAX + 1 + g.below(15) as u8;
            }
            Message::WriteTables(img)
        }
    };
    Frame::new(seq, msg).encode().as_bytes().to_vec()
}

/// The link's side of the stream: a frame (or garbage) going out in chunks, then the wait
/// for the reply.
enum Link {
    /// Nothing outstanding; the next frame after this many steps.
    Idle(u32),
    /// Bytes still to send.
    Sending(Vec<u8>),
    /// Sent; steps waited for the reply.
    Waiting(u32),
}

/// What the differential test saw of one image.
#[derive(Default, Debug)]
struct Seen {
    frames: u32,
    replies: u32,
    garbage: u32,
    /// Steps in which the EEPROM changed (a save writes a byte a step).
    eeprom_changes: u32,
    mode_changes: u32,
    advised: u32,
    rewards: u32,
    moved: u32,
    power_cycles: u32,
    /// After the power cycle the tables came from an EEPROM record.
    restored: bool,
}

/// The input stream of one run.
#[derive(Clone, Copy)]
struct Stream {
    /// The image senses with the tone detectors (else the receiver pair).
    tones: bool,
    seed: u64,
    steps: u32,
}

/// Run `avr` and `host` in lock step on `stream`; every step compare what they output and
/// hold (`host_state`: the host's `Robot` as `{:?}`; `power_cycle`: switch the host build off
/// and on, its EEPROM kept). The first difference is an error (with the step).
fn lock_step<H: Chip>(
    name: &str,
    avr: &mut AvrChip,
    host: &mut H,
    host_state: impl Fn(&H) -> String,
    power_cycle: impl Fn(&mut H),
    stream: Stream,
) -> Result<Seen, String> {
    let Stream { tones, seed, steps } = stream;
    // The whole robot's state on the chip: its `ROBOT` static, read from SRAM and rendered
    // as the host renders its `Robot` (`{:?}`), from the image's DWARF.
    let dwarf = dwarf::Dwarf::of(&image(name))?;
    let (robot_at, robot_ty) = dwarf.variable("ROBOT")?;
    let robot_len = dwarf.size(robot_ty)? as u16;
    let avr_state = |avr: &AvrChip| dwarf.render(robot_ty, &avr.sim().peek(robot_at, robot_len));
    let mut g = Gen(seed);
    let mut seen = Seen::default();
    let mut r = Readings::default();
    let (mut buttons, mut hold) = (0_u8, 0_u32);
    let mut link = Link::Idle(5);
    let (mut avr_out, mut host_out) = (Vec::new(), Vec::new());
    let mut seq = 0_u8;
    let mut eeprom = avr.eeprom();
    let mut mode = None;
    // The step at which the programs were last switched on.
    let mut on_at = 0;
    for k in 0..steps {
        // Readings: the distances a random walk (so that the brain sees its states held for
        // a while), now and then a jump; the target's magnitudes or tone bits likewise.
        for d in r.distance.iter_mut() {
            *d = if g.chance(3) {
                g.byte()
            } else {
                d.saturating_add_signed((g.below(41) as i32 - 20) as i8)
            };
        }
        if tones {
            if g.chance(20) {
                r.tones = g.below(8) as u8;
            }
            r.magnitude = [
                if g.chance(10) {
                    g.below(1024) as u16
                } else {
                    r.magnitude[0]
                },
                0,
            ];
        } else {
            for m in r.magnitude.iter_mut() {
                if g.chance(10) {
                    *m = g.below(1024) as u16;
                }
            }
        }
        // Buttons: a press held 1..8 steps (the debounce wants two), or none.
        if hold == 0 {
            hold = 1 + g.below(8);
            buttons = match g.below(12) {
                0 => button::LEARN,
                1 => button::TEST,
                2 => button::RIGHT,
                3 => button::LEFT,
                4 => button::FORWARD,
                5 => button::STOP,
                6 => g.byte() & 0x3F,
                _ => 0,
            };
        }
        hold -= 1;
        r.buttons = buttons;
        // The payload heard now and then: the target's, or another robot's, or line noise
        // (IDs out of range, which the program ignores).
        let heard = g.chance(15).then(|| Payload {
            from: match g.below(10) {
                0..7 => cal::TARGET_ID,
                7 | 8 => g.below(16) as u8,
                _ => g.byte(),
            },
            // A payload that names the target captive marks it captured for good (the
            // chaser follows it no more): only in the last tenth of the run.
            captive: match g.below(10) {
                0..5 => teachbots_brain::NO_ID,
                5..9 if k >= steps / 10 * 9 => g.below(16) as u8,
                5..9 => [0, 1, 2, 3, 5, 9, 15][g.below(7) as usize],
                _ => g.byte(),
            },
        });
        let oa = avr.step(&r, heard).map_err(|e| format!("{e:#}"))?;
        let oh = host.step(&r, heard).map_err(|e| format!("{e:#}"))?;
        let at = |what: &str| {
            format!("{name}: step {k}: {what} differ (readings {r:?}, heard {heard:?})")
        };
        // The outputs: wheel duty and direction (as speeds), lights, the IR payload, and the
        // report (behaviour, state, action, advice, reward, capture).
        if oa != oh {
            return Err(format!("{}\n avr  {oa:?}\n host {oh:?}", at("outputs")));
        }
        if avr.step_number() != k - on_at {
            return Err(at("step numbers"));
        }
        let (ma, mh) = (avr.mailbox(), host.mailbox());
        // The mailbox: mode and report. Not its table addresses (each build's own), nor its
        // `tones` flag on the host (the flag is the build's cargo feature, and the harness's
        // build of the library has none: the image's must say what it is).
        let key = |m: Option<teachbots_onboard::report::Decoded>| m.map(|m| (m.mode, m.report));
        if key(ma) != key(mh) || ma.map(|m| m.tones) != Some(tones) {
            return Err(format!(
                "{}\n avr  {ma:?}\n host {mh:?}",
                at("report mailboxes")
            ));
        }
        let m = ma.map(|m| m.mode);
        seen.mode_changes += u32::from(m != mode);
        mode = m;
        // The whole state, every field of `Robot` and its brain: the tables, the random
        // generator, the triggers, the segment, the capture and lock state, the debounce,
        // the advice and its countdown, the saver, the last output.
        let (sa, sh) = (avr_state(avr)?, host_state(host));
        if sa != sh {
            return Err(format!("{}\n avr  {sa}\n host {sh}", at("robot states")));
        }
        if avr.tables() != host.tables() {
            return Err(format!(
                "{}\n avr  {:?}\n host {:?}",
                at("tables"),
                avr.tables(),
                host.tables()
            ));
        }
        let e = avr.eeprom();
        if e != host.eeprom() {
            return Err(format!(
                "{}\n avr  {e:?}\n host {:?}",
                at("EEPROMs"),
                host.eeprom()
            ));
        }
        seen.eeprom_changes += u32::from(e != eeprom);
        eeprom = e;
        // The UART: the host build answers at once, the chip at its line rate; what the chip
        // has sent must be the start of what the host build sent.
        avr_out.extend(avr.uart_take());
        host_out.extend(host.uart_take());
        if !host_out.starts_with(&avr_out) {
            return Err(format!(
                "{}\n avr  {avr_out:02x?}\n host {host_out:02x?}",
                at("UART bytes sent")
            ));
        }
        seen.advised += u32::from(oa.report.advised);
        seen.rewards += u32::from(oa.report.reward.is_some());
        seen.moved += u32::from(oa.motor.left != 0 || oa.motor.right != 0);
        // The link's bytes for the next step's interval.
        link = match link {
            Link::Idle(0) => {
                let bytes = if g.chance(20) {
                    // Garbage: random bytes (delimiters among them), then a delimiter.
                    seen.garbage += 1;
                    let mut v: Vec<u8> = (0..1 + g.below(40)).map(|_| g.byte()).collect();
                    v.push(0);
                    v
                } else {
                    seen.frames += 1;
                    seq = seq.wrapping_add(1);
                    request(&mut g, seq)
                };
                Link::Sending(bytes)
            }
            // Half way, with the link quiet: switched off and on again (SRAM lost, the
            // EEPROM kept: the tables restored from the newer intact record, a save cut
            // short among them).
            Link::Idle(n) if on_at == 0 && k >= steps / 2 => {
                avr.reset().map_err(|e| format!("{e:#}"))?;
                power_cycle(host);
                seen.restored = !host_state(host).contains("tables: Blank");
                on_at = k + 1;
                seen.power_cycles += 1;
                Link::Idle(n)
            }
            Link::Idle(n) => Link::Idle(n - 1),
            Link::Sending(mut bytes) => {
                let rest = bytes.split_off(CHUNK.min(bytes.len()));
                avr.uart_send(&bytes);
                host.uart_send(&bytes);
                if rest.is_empty() {
                    Link::Waiting(0)
                } else {
                    Link::Sending(rest)
                }
            }
            // The reply is all out (one step more: the chip's transmitter idle again).
            Link::Waiting(n) if n > 0 && avr_out.len() == host_out.len() => {
                seen.replies += u32::from(!host_out.is_empty());
                avr_out.clear();
                host_out.clear();
                Link::Idle(g.below(12))
            }
            Link::Waiting(n) if n > 12 => {
                return Err(format!(
                    "{name}: step {k}: the chip's reply did not come out\n avr  {avr_out:02x?}\n host {host_out:02x?}"
                ));
            }
            Link::Waiting(n) => Link::Waiting(n + 1),
        };
    }
    Ok(seen)
}

/// One image against the host build of its program (`B`), on the stream of `seed`.
fn run<B: Brain + Clone + std::fmt::Debug + Send + Sync + 'static>(
    name: &str,
    tones: bool,
    seed: u64,
) -> Result<Seen, String> {
    let mut avr = AvrChip::load(&image(name), None).map_err(|e| format!("{e:#}"))?;
    let mut host = HostChip::<B>::new(MemEeprom::erased());
    if avr.settings() != host.settings() {
        return Err(format!("{name}: the host build is another program"));
    }
    let state = |h: &HostChip<B>| format!("{:?}", h.robot());
    let power_cycle = |h: &mut HostChip<B>| *h = HostChip::new(MemEeprom(h.eeprom()));
    lock_step(
        name,
        &mut avr,
        &mut host,
        state,
        power_cycle,
        Stream {
            tones,
            seed,
            steps: STEPS,
        },
    )
}

/// Both boards, both sensor models: the AVR chaser images and the host build of the same
/// program agree on every step of a stream of 10^4 steps each.
#[test]
fn the_whole_robot_program_on_the_chip_is_the_host_program_step_for_step() {
    let images = [
        ("atmega16.elf", false, 16),
        ("atmega16-tones.elf", true, 1616),
        ("atmega328p.elf", false, 328),
        ("atmega328p-tones.elf", true, 328_328),
    ];
    let results: Vec<_> = std::thread::scope(|s| {
        let runs: Vec<_> = images
            .iter()
            .map(|&(name, tones, seed)| {
                s.spawn(move || {
                    let r = if tones {
                        run::<ChaserTones>(name, tones, seed)
                    } else {
                        run::<teachbots_brain::ChaserBrain>(name, tones, seed)
                    };
                    (name, r)
                })
            })
            .collect();
        runs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (name, r) in results {
        let seen = r.unwrap_or_else(|e| panic!("{e}"));
        eprintln!("{name}: {STEPS} steps, {seen:?}");
        // The stream reached what it is for.
        assert!(seen.frames > 300 && seen.replies > 200, "{name}: {seen:?}");
        assert!(seen.garbage > 50, "{name}: {seen:?}");
        assert!(seen.eeprom_changes > 500, "{name}: {seen:?}");
        assert!(seen.mode_changes > 50, "{name}: {seen:?}");
        assert!(seen.advised > 100, "{name}: {seen:?}");
        assert!(seen.rewards > 50, "{name}: {seen:?}");
        assert!(seen.moved > 1000, "{name}: {seen:?}");
        assert!(seen.power_cycles == 1 && seen.restored, "{name}: {seen:?}");
    }
}

/// The test fails when the two sides are fed differently: one distance reading a quarter
/// of its range off on the host's side from step 50 on.
#[test]
fn a_perturbed_input_is_caught() {
    #[derive(Debug)]
    struct Off(HostChip<teachbots_brain::ChaserBrain>, u32);
    impl Chip for Off {
        fn step(
            &mut self,
            r: &Readings,
            heard: Option<Payload>,
        ) -> anyhow::Result<teachbots_brain::Output> {
            self.1 += 1;
            let mut r = *r;
            if self.1 > 50 {
                r.distance[0] = r.distance[0].wrapping_add(64);
            }
            self.0.step(&r, heard)
        }
        fn mailbox(&self) -> Option<teachbots_onboard::report::Decoded> {
            self.0.mailbox()
        }
        fn tables(&self) -> TableImage {
            self.0.tables()
        }
        fn load(&mut self, img: &TableImage) -> anyhow::Result<()> {
            self.0.load(img)
        }
        fn describe(&self) -> String {
            self.0.describe()
        }
        fn fresh(&self) -> anyhow::Result<Box<dyn Chip>> {
            self.0.fresh()
        }
        fn eeprom(&self) -> Vec<u8> {
            self.0.eeprom()
        }
        fn settings(&self) -> (teachbots_brain::Config, u32) {
            self.0.settings()
        }
        fn uart_send(&mut self, bytes: &[u8]) {
            self.0.uart_send(bytes);
        }
        fn uart_take(&mut self) -> Vec<u8> {
            self.0.uart_take()
        }
    }
    let mut avr = AvrChip::load(&image("atmega16.elf"), None).unwrap();
    let mut host = Off(HostChip::new(MemEeprom::erased()), 0);
    let state = |h: &Off| format!("{:?}", h.0.robot());
    let power_cycle = |h: &mut Off| h.0 = HostChip::new(MemEeprom(h.0.eeprom()));
    let e = lock_step(
        "atmega16.elf",
        &mut avr,
        &mut host,
        state,
        power_cycle,
        Stream {
            tones: false,
            seed: 16,
            steps: 2_000,
        },
    )
    .unwrap_err();
    assert!(e.contains("differ"), "{e}");
}

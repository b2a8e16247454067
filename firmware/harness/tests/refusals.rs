//! The harness refuses what does not fit, with an error or a count, never a panic or
//! simavr's abort() (issue 20, item 5). Needs `scripts/firmware build` first (the images in
//! firmware/target/).

use std::path::PathBuf;

use teachbots_brain::{Levels, SensorModel, ToneCal};
use teachbots_onboard::cal;
use teachbots_sim::{Scenario, World};
use teachbots_simavr::Sim;
use teachbots_simavr::pil::{AvrChip, ChipController, misfit};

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

#[test]
fn a_uart_flood_is_dropped_and_counted() {
    let mut sim = Sim::load("atmega16", &image("atmega16.elf"), 8_000_000).unwrap();
    let flood = vec![0x55_u8; 10_000];
    let queued = sim.uart_send(&flood);
    assert_eq!(queued, 4096, "the queue holds 4,096 bytes");
    assert_eq!(sim.uart_dropped(), 10_000 - 4096);
    assert_eq!(sim.uart_send(&[1, 2, 3]), 0, "still full");
    assert_eq!(sim.uart_dropped(), 10_000 - 4096 + 3);
    // The program runs on through the bytes it is given (the firmware's own ring drops what
    // it cannot take, as a UART overrun does).
    sim.run(8_000_000 / 10).unwrap();
}

#[test]
fn peek_and_poke_stay_inside_the_chips_data_space() {
    let mut sim = Sim::load("atmega16", &image("atmega16.elf"), 8_000_000).unwrap();
    let end = sim.ramend();
    assert_eq!(
        end, 0x45F,
        "ATmega16: 1 KiB of SRAM after 0x60 bytes of registers and I/O"
    );
    assert_eq!(
        sim.peek(end - 1, 10).len(),
        2,
        "only the bytes up to RAMEND"
    );
    assert!(sim.peek(end + 1, 4).is_empty());
    assert!(sim.peek(u16::MAX, 4).is_empty());
    assert_eq!(sim.poke(end - 1, &[7; 10]), 2);
    assert_eq!(sim.peek(end - 1, 2), [7, 7]);
    assert_eq!(sim.poke(end + 1, &[1, 2]), 0);
    assert_eq!(sim.poke(u16::MAX, &[1; 300]), 0);
}

#[test]
fn an_image_too_large_for_the_core_is_refused() {
    // The generic probe's atmega16 image is larger than an ATmega8's 8 KiB of flash (the
    // robot programs now fit 8 KiB): simavr would abort() the whole process; the harness says
    // why.
    let e = Sim::load("atmega8", &image("atmega16-probe.elf"), 8_000_000).unwrap_err();
    let msg = format!("{e:#}");
    assert!(msg.contains("more than core atmega8's 8192"), "{msg}");
}

#[test]
fn what_is_not_an_avr_elf_is_refused() {
    // This test program itself: an ELF, but not for the AVR.
    let me = std::env::current_exe().unwrap();
    let msg = format!("{:#}", Sim::load("atmega16", &me, 8_000_000).unwrap_err());
    assert!(msg.contains("is not an AVR image"), "{msg}");
    let not_elf = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml");
    let msg = format!(
        "{:#}",
        Sim::load("atmega16", &not_elf, 8_000_000).unwrap_err()
    );
    assert!(msg.contains("is not an ELF file"), "{msg}");
    let msg = format!(
        "{:#}",
        Sim::load("atmega16", &not_elf.with_extension("nothing"), 8_000_000).unwrap_err()
    );
    assert!(msg.contains("cannot read"), "{msg}");
    let msg = format!(
        "{:#}",
        Sim::load("atmega9999", &image("atmega16.elf"), 8_000_000).unwrap_err()
    );
    assert!(msg.contains("no core atmega9999"), "{msg}");
}

#[test]
fn the_target_image_is_refused_in_the_chasers_slot() {
    for board in ["atmega16", "atmega328p"] {
        let e = AvrChip::load(&image(&format!("{board}-target.elf")), None).unwrap_err();
        let msg = format!("{e:#}");
        assert!(msg.contains("the target's program (robot ID 4)"), "{msg}");
        assert!(
            msg.contains("cannot take a chaser's controller slot"),
            "{msg}"
        );
        // The chaser's own images load.
        AvrChip::load(&image(&format!("{board}.elf")), None).unwrap();
        AvrChip::load(&image(&format!("{board}-teach.elf")), None).unwrap();
    }
}

/// `follow-training` (the teaching scenario) with `edit` applied: a world to put a chip in.
fn follow_training(edit: impl FnOnce(&mut Scenario)) -> World {
    let mut s = Scenario::builtin("follow-training").unwrap();
    edit(&mut s);
    World::new(&s).unwrap()
}

/// Why `elf` is refused in `world`'s chaser slot (None: it fits).
fn refusal(elf: &str, world: &World) -> Option<String> {
    let chip = AvrChip::load(&image(elf), None).unwrap();
    ChipController::fitted(Box::new(chip), world)
        .err()
        .map(|e| format!("{e:#}"))
}

#[test]
fn an_image_fits_only_a_world_with_its_settings() {
    for board in ["atmega16", "atmega328p"] {
        // The image for teaching runs with follow-training's settings (captures and escape
        // off), the chaser's program with the defaults (captures after 2 s, escape after 5 s).
        let teach = format!("{board}-teach.elf");
        let chaser = format!("{board}.elf");
        assert_eq!(refusal(&teach, &follow_training(|_| {})), None);
        let defaults = follow_training(|s| {
            s.brain.capture_hold_ms = 2000;
            s.brain.escape_ms = 5000;
        });
        assert_eq!(refusal(&chaser, &defaults), None);
        let msg = refusal(&chaser, &follow_training(|_| {})).expect("refused");
        assert!(
            msg.contains("does not fit the world of scenario `follow-training`"),
            "{msg}"
        );
        assert!(
            msg.contains("brain.capture_hold_ms: the image's is 2000, the world's 0"),
            "{msg}"
        );
        assert!(
            msg.contains("brain.escape_ms: the image's is 5000, the world's 0"),
            "{msg}"
        );
        assert!(
            !msg.contains("sensor model") && !msg.contains("control step"),
            "{msg}"
        );
        let msg =
            refusal(&teach, &follow_training(|s| s.brain.drive.follow_turn = 30)).expect("refused");
        assert!(
            msg.contains("brain.drive.follow_turn: the image's is 25, the world's 30"),
            "{msg}"
        );
    }
}

#[test]
fn an_image_with_another_sensor_model_is_refused() {
    for board in ["atmega16", "atmega328p"] {
        let pair = |s: &mut Scenario| {
            s.brain.capture_hold_ms = 2000;
            s.brain.escape_ms = 5000;
        };
        // The tone-detector chaser in a world of receiver pairs.
        let msg = refusal(&format!("{board}-tones.elf"), &follow_training(pair)).expect("refused");
        assert!(
            msg.contains(
                "sensor model (brain.sense.model): the image senses the target with the tone detectors (`tones`), the world with the receiver pair (`pair`)"
            ),
            "{msg}"
        );
        // ... and the receiver-pair chaser in a world of tone detectors; each fits its own.
        let tones = |s: &mut Scenario| {
            pair(s);
            s.brain.sense.model = SensorModel::Tones(ToneCal {
                detect: Levels::new(8000, 7000),
                close: Levels::new(250_000, 200_000),
                far: Levels::new(50_000, 60_000),
            });
        };
        let msg = refusal(&format!("{board}.elf"), &follow_training(tones)).expect("refused");
        assert!(
            msg.contains("the image senses the target with the receiver pair"),
            "{msg}"
        );
        assert_eq!(
            refusal(&format!("{board}-tones.elf"), &follow_training(tones)),
            None
        );
    }
}

#[test]
fn an_image_with_another_control_step_is_refused() {
    for board in ["atmega16", "atmega328p"] {
        let world = follow_training(|s| s.physics.control_step_ms = 16);
        let msg = refusal(&format!("{board}-teach.elf"), &world).expect("refused");
        assert!(
            msg.contains(
                "control step (physics.control_step_ms): the image's is 32 ms, the world's 16 ms"
            ),
            "{msg}"
        );
    }
}

#[test]
fn misfit_ignores_only_the_models_calibration() {
    // Every field named: a world equal but for the model's calibration fits.
    let image = cal::image_config(false, false);
    let mut world = image;
    world.sense.model = SensorModel::Pair(teachbots_brain::LocatorCal {
        k: 1 << 26,
        half_sep: 3,
    });
    assert!(misfit(&image, 32, &world, 32).is_empty());
    world.follow_gain = 2;
    assert_eq!(
        misfit(&image, 32, &world, 32),
        ["brain.follow_gain: the image's is 1, the world's 2"]
    );
}

//! Processor in the loop: the chaser's robot program (AVR image on simavr) in the world's
//! controller slot, against the same program compiled for the host fed the same readings.
//! Needs `scripts/firmware build` first (the images in firmware/target/).

use std::path::PathBuf;

use teachbots_brain::Mode;
use teachbots_sim::{Controller, Kind, Scenario, World};
use teachbots_simavr::pil::{AvrChip, ChipController, HostChip, MemEeprom};

const LEARN_FOLLOW: Mode = Mode {
    learn_avoid: false,
    learn_follow: true,
};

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

fn world_with(chip: ChipController) -> (World, usize) {
    let s = Scenario::resolve("follow-training").unwrap();
    let mut w = World::new(&s).unwrap();
    let i = w
        .robots()
        .iter()
        .position(|r| r.kind() == Kind::Chaser)
        .unwrap();
    w.set_controller(i, Controller::External(Box::new(chip)))
        .unwrap();
    (w, i)
}

/// Same world, same seed: the AVR image and the host's build of the same program make the
/// same decisions step for step (outputs and tables), in learning mode with advice.
#[test]
fn the_avr_chaser_in_the_slot_is_the_host_program_bit_for_bit() {
    for board in ["atmega328p-teach.elf", "atmega16-teach.elf"] {
        let avr = AvrChip::load(&image(board), None).unwrap();
        let s = Scenario::resolve("follow-training").unwrap();
        let cfg = s.brain;
        let (mut wa, i) = world_with(ChipController::new(Box::new(avr), &cfg));
        let (mut wh, _) = world_with(ChipController::new(
            Box::new(HostChip::<teachbots_onboard::brains::TeachChaser>::new(
                MemEeprom::erased(),
            )),
            &cfg,
        ));
        for w in [&mut wa, &mut wh] {
            w.set_mode(i, LEARN_FOLLOW).unwrap();
        }
        let mut moved = 0;
        let mut rewards = 0;
        for k in 0..1500_u32 {
            // Advice now and then, as a teacher holds a button.
            let advice = match (k / 40) % 5 {
                1 => Some(teachbots_brain::FollowAction::TurnLeft),
                3 => Some(teachbots_brain::FollowAction::Forward),
                _ => None,
            };
            for w in [&mut wa, &mut wh] {
                w.set_advice(i, advice).unwrap();
                w.step();
            }
            let (oa, oh) = (wa.robots()[i].output(), wh.robots()[i].output());
            assert_eq!(oa, oh, "{board}: step {k}");
            let o = oa.unwrap();
            moved += usize::from(o.motor.left != 0 || o.motor.right != 0);
            rewards += usize::from(o.report.reward.is_some());
        }
        let ca = wa.external::<ChipController>(i).unwrap();
        assert_eq!(ca.fault(), None);
        assert_eq!(
            wa.robots()[i].mode(),
            LEARN_FOLLOW,
            "{board}: the learn button took"
        );
        assert_eq!(
            wa.robots()[i].follow_table(),
            wh.robots()[i].follow_table(),
            "{board}"
        );
        assert_eq!(wa.robots()[i].avoid_table(), wh.robots()[i].avoid_table());
        assert!(moved > 1000, "{board}: the wheels turned in {moved} steps");
        assert!(rewards > 10, "{board}: {rewards} rewards");
        // Both worlds went the same way.
        assert_eq!(wa.robots()[i].pose(), wh.robots()[i].pose(), "{board}");
    }
}

/// The ADC reads the code the harness means: each 10-bit code set as millivolts on ADC5
/// (the right receiver, the program's last conversion of a step) reads back as that code.
#[test]
fn adc_codes_round_trip() {
    use teachbots_onboard::inputs::Readings;
    use teachbots_simavr::pil::Chip as _;
    let mut avr = AvrChip::load(&image("atmega328p-teach.elf"), None).unwrap();
    let mut bad = Vec::new();
    for c in (0..1024_u16).step_by(7).chain([1023]) {
        let r = Readings {
            magnitude: [0, c],
            ..Readings::default()
        };
        avr.step(&r, None).unwrap();
        let v = avr.sim().peek(0x78, 2);
        let got = u16::from_le_bytes([v[0], v[1]]);
        if got != c {
            bad.push((c, got));
        }
    }
    assert!(bad.is_empty(), "codes read back wrong: {bad:?}");
}

//! E3 taught to the AVR chaser (the lab arm of processor in the loop): the same criterion
//! time, tables and test as the host build of the same robot program fed the same quantised
//! readings, bit for bit, on both boards' teaching images. Needs `scripts/firmware build`.

use std::path::PathBuf;

use teachbots_simavr::arm::{TaughtChaser, e3};

#[test]
fn e3_on_the_avr_is_e3_on_the_host_build_of_the_program_bit_for_bit() {
    let host = e3(TaughtChaser::HostChip, 1, 300.0, 120.0).unwrap();
    let float = e3(TaughtChaser::Simulator, 1, 300.0, 120.0).unwrap();
    // Both boards' teaching images: the same program on two cores and clocks (the 328P's
    // 16 ms half ticks, its 74HC595 lights) must teach and test exactly as the host build.
    for board in ["atmega16", "atmega328p"] {
        let elf =
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../target/{board}-teach.elf"));
        assert!(
            elf.exists(),
            "{} is missing: run scripts/firmware build",
            elf.display()
        );
        let avr = e3(TaughtChaser::Avr(&elf), 1, 300.0, 120.0).unwrap();
        // What the chip changes against the simulator's float sensor model (printed with
        // --nocapture; `teachbots e3-chip` prints the same arms for the README's table).
        for (name, r) in [
            ("simulator brain, float sensors", &float),
            ("host build of the program, chip readings", &host),
            ("AVR image on simavr", &avr),
        ] {
            let t = r.test.as_ref().unwrap();
            eprintln!(
                "E3 simulated human, seed 1, 300 s, {board}: {name}: criterion {:?} s, states met {}, like expert {}, test goal {:.1} %, in view {:.1} %, mean gap {:.1} cm",
                r.criterion_s,
                r.states_met,
                r.like_expert,
                t.goal_pct,
                t.in_view_pct,
                t.mean_gap_cm
            );
        }
        assert_eq!(
            serde_json::to_string(&avr).unwrap(),
            serde_json::to_string(&host).unwrap(),
            "{board}: every figure of the arm, bit for bit"
        );
    }
    assert!(
        host.states_met > 0,
        "the teaching met follow states: {host:?}"
    );
    let test = host.test.as_ref().unwrap();
    assert!(test.in_view_pct > 0.0, "{test:?}");
}

/// E3b, E3 with the tone detectors (the paper's real robot): follow-training with
/// `model = "tones"`, both boards' tone-detector teaching images equal to the host build of
/// that program (`TeachChaserTones`), bit for bit.
#[test]
fn e3_with_the_tone_detectors_on_the_avr_is_its_host_build_bit_for_bit() {
    use teachbots_simavr::arm::{Model, e3_with};
    let host = e3_with(Model::Tones, TaughtChaser::HostChip, 1, 300.0, 120.0).unwrap();
    let float = e3_with(Model::Tones, TaughtChaser::Simulator, 1, 300.0, 120.0).unwrap();
    for board in ["atmega16", "atmega328p"] {
        let elf = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join(format!("../target/{board}-teach-tones.elf"));
        assert!(
            elf.exists(),
            "{} is missing: run scripts/firmware build",
            elf.display()
        );
        let avr = e3_with(Model::Tones, TaughtChaser::Avr(&elf), 1, 300.0, 120.0).unwrap();
        for (name, r) in [
            ("simulator brain, float sensors", &float),
            ("host build of the program, chip readings", &host),
            ("AVR image on simavr", &avr),
        ] {
            eprintln!(
                "E3b (tones) simulated human, seed 1, 300 s, {board}: {name}: criterion {:?} s, states met {}, like expert {}, test {:?}",
                r.criterion_s, r.states_met, r.like_expert, r.test
            );
        }
        assert_eq!(
            serde_json::to_string(&avr).unwrap(),
            serde_json::to_string(&host).unwrap(),
            "{board}: every figure of the arm, bit for bit"
        );
    }
    // The pair's teaching image is refused in the tones world (and the tones image in the
    // pair's): the arm checks the image against the world.
    let pair_elf = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/atmega16-teach.elf");
    let err = e3_with(Model::Tones, TaughtChaser::Avr(&pair_elf), 1, 5.0, 1.0).unwrap_err();
    assert!(format!("{err:#}").contains("sensor model"), "{err:#}");
    assert!(
        host.states_met > 0,
        "the teaching met follow states: {host:?}"
    );
}

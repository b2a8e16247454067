//! `teachbots e3-chip`: what the chip's quantisation changes in E3. The simulated human
//! teaches the chaser in `follow-training` for 300 s, then a 2-minute test, as `reproduce`'s E3
//! (same seed scheme), three times: the simulator's brain on the float sensor model (E3's own
//! arm), the robot program for teaching compiled for the host and fed the readings the chip
//! sees (ADC bits, the receivers' magnitude scale), and the robot program's ELF on simavr. The
//! last two must agree bit for bit (`firmware/harness/tests/e3.rs` asserts it); the first two
//! differ by what the quantisation changes and by what the README lists besides (the chip
//! takes no relocation interrupts, sees the button through its debounce and draws from its
//! own generator; its configuration is built into the image, and an image whose settings are
//! not follow-training's is refused). `--model tones` runs E3b: follow-training with the tone
//! detectors, the image `<board>-teach-tones.elf` and its host build (`TeachChaserTones`).

use std::path::PathBuf;

/// The target sensors E3 runs with.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    /// The receiver pair (follow-training as it is: E3).
    Pair,
    /// The three tone detectors, the paper's real robot (follow-training with
    /// `model = "tones"`: E3b).
    Tones,
}

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The robot program for teaching (default: firmware/target/atmega16-teach.elf, with
    /// --model tones firmware/target/atmega16-teach-tones.elf).
    #[arg(long)]
    elf: Option<PathBuf>,
    /// The target sensors of the world, the host build and the image.
    #[arg(long, value_enum, default_value_t = Model::Pair)]
    model: Model,
    /// The seed, as `reproduce --seed`.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Teaching time, s (E3: 300).
    #[arg(long, default_value_t = 300.0, value_parser = crate::num::float(1.0, 86_400.0))]
    teach_s: f64,
    /// Test time after the teaching, s (E3: 120).
    #[arg(long, default_value_t = 120.0, value_parser = crate::num::float(1.0, 86_400.0))]
    test_s: f64,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

#[cfg(not(feature = "avr"))]
pub fn run(_: Args) -> anyhow::Result<()> {
    anyhow::bail!("e3-chip: {}", crate::emulate::NO_AVR)
}

#[cfg(feature = "avr")]
pub fn run(a: Args) -> anyhow::Result<()> {
    use anyhow::Context as _;
    use teachbots_lab::follow::TeachResult;
    use teachbots_simavr::arm::{self, TaughtChaser, e3_with};
    use teachbots_simavr::pil::Quantiser;

    let model = match a.model {
        Model::Pair => arm::Model::Pair,
        Model::Tones => arm::Model::Tones,
    };
    let elf = a.elf.clone().unwrap_or_else(|| {
        PathBuf::from(match a.model {
            Model::Pair => "firmware/target/atmega16-teach.elf",
            Model::Tones => "firmware/target/atmega16-teach-tones.elf",
        })
    });
    anyhow::ensure!(
        elf.exists(),
        "{} is missing: run scripts/firmware build",
        elf.display()
    );
    let ft = arm::follow_training(model)?;
    let world = teachbots_sim::World::new(&ft)?;
    // Before any arm runs: refused, naming what differs, unless the image runs with
    // follow-training's sensor model, control step and brain settings (the image for
    // teaching does; the chaser's program, with captures and escape on, does not).
    let chip = teachbots_simavr::pil::AvrChip::load(&elf, None)
        .with_context(|| format!("cannot run {} on simavr", elf.display()))?;
    teachbots_simavr::pil::ChipController::fitted(Box::new(chip), &world)
        .with_context(|| format!("e3-chip --elf {}", elf.display()))?;
    let q = Quantiser::for_world(world.config());
    let float = e3_with(model, TaughtChaser::Simulator, a.seed, a.teach_s, a.test_s)?;
    let host = e3_with(model, TaughtChaser::HostChip, a.seed, a.teach_s, a.test_s)?;
    let avr = e3_with(model, TaughtChaser::Avr(&elf), a.seed, a.teach_s, a.test_s)?;
    let same = serde_json::to_string(&avr)? == serde_json::to_string(&host)?;
    let arms: [(&str, &TeachResult); 3] = [
        ("simulator's brain, float sensors", &float),
        ("host build of the program, chip readings", &host),
        ("the AVR image on simavr", &avr),
    ];
    if a.json {
        let rows: Vec<_> = arms
            .iter()
            .map(|(name, r)| serde_json::json!({ "pupil": name, "result": r }))
            .collect();
        let out = serde_json::json!({
            "seed": a.seed,
            "model": format!("{:?}", a.model).to_lowercase(),
            "teach_s": a.teach_s,
            "test_s": a.test_s,
            "elf": elf.display().to_string(),
            "quantisation": q.describe(),
            "arms": rows,
            "avr_equals_host_build": same,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!(
            "E3{}: the simulated human teaches the chaser in follow-training{} for {} s, then a {} s test; seed {}",
            if a.model == Model::Tones { "b" } else { "" },
            if a.model == Model::Tones {
                " with the tone detectors (model = \"tones\")"
            } else {
                ""
            },
            a.teach_s,
            a.test_s,
            a.seed
        );
        println!("the chip's readings: {}", q.describe());
        println!(
            "{:<42} {:>11} {:>10} {:>11} {:>7} {:>9} {:>11}",
            "pupil",
            "criterion s",
            "states met",
            "like expert",
            "goal %",
            "in view %",
            "mean gap cm"
        );
        for (name, r) in arms {
            let crit = r
                .criterion_s
                .map_or_else(|| "not met".to_string(), |s| format!("{s:.1}"));
            let (goal, view, gap) = r.test.as_ref().map_or((f64::NAN, f64::NAN, f64::NAN), |t| {
                (t.goal_pct, t.in_view_pct, t.mean_gap_cm)
            });
            println!(
                "{name:<42} {crit:>11} {:>8}/9 {:>9}/9 {goal:>7.1} {view:>9.1} {gap:>11.1}",
                r.states_met, r.like_expert
            );
        }
        println!(
            "the AVR image ({}) and the host build: {}",
            elf.display(),
            if same {
                "the same in every figure, the table and the curve, bit for bit"
            } else {
                "DIFFERENT (they must agree: firmware/harness/tests/e3.rs)"
            }
        );
    }
    anyhow::ensure!(
        same,
        "the AVR image and the host build of the program disagree on E3"
    );
    Ok(())
}

//! The lab arm of processor in the loop: E3 (the simulated human teaches the chaser in
//! `follow-training`, then a 2-minute test with the taught table) with the chaser's robot
//! program in its controller slot — on simavr ([`AvrChip`]), or compiled for the host and fed
//! the same readings ([`HostChip`]) — beside E3's own arm (the simulator's brain on the float
//! sensor model). Same scenario, seed, teacher, training target and durations as `reproduce`'s
//! E3 (`seed` is reproduce's `--seed`).

use std::path::Path;

use teachbots_lab::follow::{Arm, PutController, TeachResult, TeacherKind, teach_with};
use teachbots_lab::sections::LabSections;
use teachbots_lab::settings::Part;
use teachbots_link::wire::TableImage;
use teachbots_sim::{Controller, Scenario, World};

use teachbots_onboard::brains::{TeachChaser, TeachChaserTones};

use crate::pil::{AvrChip, Chip, ChipController, HostChip, MemEeprom};

/// Which chaser E3 teaches.
#[derive(Clone, Copy, Debug)]
pub enum TaughtChaser<'a> {
    /// The simulator's own brain (E3 as `reproduce` runs it).
    Simulator,
    /// The robot program for teaching (`TeachChaser`) compiled for the host, on the chip's
    /// readings.
    HostChip,
    /// The robot program's ELF on simavr (an image for teaching, `<board>-teach.elf`).
    Avr(&'a Path),
}

/// The simulated human's index among E3's teachers (`TeacherKind::ALL`).
pub const E3_HUMAN: u32 = 1;

/// The sensor model E3 runs with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    /// The receiver pair (`follow-training` as it is; E3).
    Pair,
    /// The tone detectors (`follow-training` with `model = "tones"`, the scenario's own tone
    /// levels; E3b, the paper's real robot).
    Tones,
}

/// `follow-training` with the sensor model `model`.
pub fn follow_training(model: Model) -> anyhow::Result<Scenario> {
    let ft = Scenario::builtin("follow-training")?;
    if model == Model::Pair {
        return Ok(ft);
    }
    let pair = "model = \"pair\"";
    anyhow::ensure!(
        ft.text.matches(pair).count() == 1,
        "follow-training: no single `{pair}` to set to tones"
    );
    let text = ft.text.replace(pair, "model = \"tones\"");
    Ok(Scenario::from_toml(
        &text,
        "builtin:follow-training (model = \"tones\")",
        None,
    )?)
}

/// E3 with the simulated human teaching `chaser` for `teach_s`, then a `test_s` test.
pub fn e3(
    chaser: TaughtChaser<'_>,
    seed: u64,
    teach_s: f64,
    test_s: f64,
) -> anyhow::Result<TeachResult> {
    e3_with(Model::Pair, chaser, seed, teach_s, test_s)
}

/// [`e3`] with the sensor model `model` (the host build and the image for teaching must
/// carry it: [`TeachChaserTones`], `<board>-teach-tones.elf`, for the tone detectors).
pub fn e3_with(
    model: Model,
    chaser: TaughtChaser<'_>,
    seed: u64,
    teach_s: f64,
    test_s: f64,
) -> anyhow::Result<TeachResult> {
    let ft = follow_training(model)?;
    let lab = LabSections::of(&ft)?;
    let arm = Arm {
        scenario: &ft,
        teacher: TeacherKind::SimulatedHuman,
        teach_s,
        stop_at_criterion: false,
        training: Some(lab.training),
        config: None,
    };
    let s = Part::E3(E3_HUMAN).seed(seed);
    let put = |w: &mut World, i: usize| -> anyhow::Result<()> {
        let r = w.robot(i)?;
        let follow = r
            .follow_table()
            .copied()
            .unwrap_or_else(teachbots_brain::QTable::zeroed);
        // The EEPROM holds the world's starting tables, as if saved on the robot; the lesson
        // then loads its starting follow table as it does into any chaser.
        let e = MemEeprom::with_tables(&TableImage::of(r.avoid_table(), &follow));
        let chip: Box<dyn Chip> = match chaser {
            TaughtChaser::Avr(elf) => Box::new(AvrChip::load(elf, Some(&e))?),
            _ if model == Model::Tones => Box::new(HostChip::<TeachChaserTones>::new(e)),
            _ => Box::new(HostChip::<TeachChaser>::new(e)),
        };
        // Refused unless the chip runs with follow-training's sensor model, control step and
        // brain settings (the image for teaching does). The training target's relocations
        // reach it as they reach the simulator's brain (a jumped request on its UART).
        let c = ChipController::fitted(chip, w)?.told_of_jumps();
        w.set_controller(i, Controller::External(Box::new(c)))?;
        Ok(())
    };
    let put: Option<PutController<'_, anyhow::Error>> = match chaser {
        TaughtChaser::Simulator => None,
        _ => Some(&put),
    };
    let (r, world) = teach_with(&arm, lab.teacher, s, Some(test_s), put)?;
    if let Some(w) = &world {
        let i = teachbots_lab::lesson::first_of(w, teachbots_sim::Kind::Chaser);
        if let Some(f) = i
            .and_then(|i| w.external::<ChipController>(i))
            .and_then(|c| c.fault())
        {
            anyhow::bail!("the chip stopped: {f}");
        }
    }
    Ok(r)
}

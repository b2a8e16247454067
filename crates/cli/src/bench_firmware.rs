//! `teachbots bench firmware`: processor-in-the-loop speed. The robot program's ELF on
//! simavr in the chaser's slot of `follow-training`, taught by the simulated human with the
//! training target moving, as `teachbots teach --firmware` runs it (the world, the lesson and
//! the chip all counted): real-time factor (simulated seconds per wall second) and simulated
//! MHz (the chip's clock cycles per wall second, sleeping included). Medians of the repeats.

use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The images (default: firmware/target/atmega16-teach.elf and atmega328p-teach.elf).
    #[arg(long = "elf")]
    elfs: Vec<PathBuf>,
    /// Control steps per repeat (32 ms each).
    #[arg(long, default_value_t = 3125, value_parser = crate::num::int(1_u32, 10_000_000))]
    steps: u32,
    /// Repeats (the median is reported).
    #[arg(long, default_value_t = 3, value_parser = crate::num::int(1_u32, 1000))]
    repeats: u32,
    /// Print JSON rows instead of a table.
    #[arg(long)]
    json: bool,
}

#[cfg(not(feature = "avr"))]
pub fn run(_: Args) -> anyhow::Result<()> {
    anyhow::bail!("bench firmware: {}", crate::emulate::NO_AVR)
}

#[cfg(feature = "avr")]
pub fn run(a: Args) -> anyhow::Result<()> {
    use std::time::Instant;

    use teachbots_lab::follow::TeacherKind;
    use teachbots_lab::lesson::{Lesson, PutInSlot, SimPupil};
    use teachbots_lab::sections::LabSections;
    use teachbots_sim::{Scenario, World};
    use teachbots_simavr::pil::ChipController;

    let elfs = if a.elfs.is_empty() {
        ["atmega16-teach.elf", "atmega328p-teach.elf"]
            .map(|n| PathBuf::from("firmware/target").join(n))
            .to_vec()
    } else {
        a.elfs.clone()
    };
    let ft = Scenario::builtin("follow-training")?;
    let lab = LabSections::of(&ft)?;
    let seed = ft.seed;
    let mut rows = Vec::new();
    for elf in &elfs {
        anyhow::ensure!(
            elf.exists(),
            "{} is missing: run scripts/firmware build",
            elf.display()
        );
        let mut runs = Vec::new();
        for _ in 0..a.repeats {
            // The lab's recipe, the chip in the chaser's slot with the chaser's own tables.
            let put = |w: &mut World, i: usize| -> anyhow::Result<()> {
                let r = w.robot(i)?;
                let (avoid, follow) = (
                    *r.avoid_table(),
                    r.follow_table().copied().unwrap_or_default(),
                );
                crate::avr::put_chip(w, i, elf, &avoid, &follow, None).map(drop)
            };
            let pupil = SimPupil::recipe(&ft)
                .training(Some(lab.training))
                .in_slot(Some(Box::new(put) as PutInSlot<'_, anyhow::Error>))
                .build()?;
            let i = pupil.chaser();
            let mut lesson = Lesson::new(pupil);
            let mut teacher = TeacherKind::SimulatedHuman.make(lab.teacher, seed);
            let cycles = |l: &Lesson<SimPupil>| {
                l.pupil()
                    .world()
                    .external::<ChipController>(i)
                    .map_or(0, |c| c.chip().cycles())
            };
            let c0 = cycles(&lesson);
            let t = Instant::now();
            for _ in 0..a.steps {
                lesson.step(teacher.as_mut())?;
            }
            let secs = t.elapsed().as_secs_f64();
            if let Some(f) = crate::avr::fault(lesson.pupil().world(), i) {
                anyhow::bail!("{}: the chip stopped: {f}", elf.display());
            }
            runs.push((secs, cycles(&lesson) - c0));
        }
        runs.sort_by(|x, y| x.0.total_cmp(&y.0));
        let (secs, cycles) = runs[runs.len() / 2];
        let sim_s = f64::from(a.steps) * 0.032;
        rows.push(serde_json::json!({
            "elf": elf.display().to_string(),
            "steps": a.steps,
            "repeats": a.repeats,
            "simulated_s": sim_s,
            "wall_s_median": secs,
            "real_time_factor": sim_s / secs,
            "simulated_mhz": cycles as f64 / secs / 1e6,
        }));
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(());
    }
    println!(
        "processor in the loop: follow-training, the simulated human teaching, {} steps × {} repeats (median)",
        a.steps, a.repeats
    );
    println!("machine: {}", crate::bench::cpu_model());
    println!(
        "{:<44} {:>10} {:>10} {:>12} {:>14}",
        "image", "sim s", "wall s", "× real time", "simulated MHz"
    );
    for r in &rows {
        println!(
            "{:<44} {:>10.1} {:>10.3} {:>12.1} {:>14.1}",
            r["elf"].as_str().unwrap_or(""),
            r["simulated_s"].as_f64().unwrap_or(0.0),
            r["wall_s_median"].as_f64().unwrap_or(0.0),
            r["real_time_factor"].as_f64().unwrap_or(0.0),
            r["simulated_mhz"].as_f64().unwrap_or(0.0),
        );
    }
    println!("bar: ≥ 1× real time (teaching in the browser); goal ≥ 20×");
    Ok(())
}

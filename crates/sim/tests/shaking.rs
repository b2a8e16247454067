use teachbots_brain::{Behaviour, Config, SensorModel};
use teachbots_sim::render::{Series, plot_png, plot_svg};
use teachbots_sim::{Kind, Pose};

use crate::common::{FULL, STOP, scenario_with, world};

/// Speed after a sudden stop from full speed: it overshoots below zero (the robot rolls back),
/// crosses zero several times, and settles within about a second. Writes the figure
/// `stop-overshoot.png` / `.svg` into the test temp dir (copied to `crates/sim/figures/`).
#[test]
fn sudden_stop_overshoots_and_rocks() {
    let s = scenario_with(&[(Kind::Target, 4, [20.0, 100.0, 0.0])], true);
    let mut w = world(&s);
    w.override_wheels(0, Some(FULL)).unwrap();
    let mut pts = Vec::new();
    for _ in 0..40 {
        w.step();
    }
    let t0 = w.time_ms();
    let before = w.robots()[0].speed();
    w.override_wheels(0, Some(STOP)).unwrap();
    for _ in 0..60 {
        w.step();
        pts.push(((w.time_ms() - t0) as f64 / 1000.0, w.robots()[0].speed()));
    }
    let mut series = vec![(-0.032 * 5.0, before)];
    series.extend((1..5).map(|k| (-0.032 * f64::from(5 - k), before)));
    series.push((0.0, before));
    series.extend(pts.iter().copied());
    let min = pts.iter().map(|p| p.1).fold(f64::MAX, f64::min);
    let crossings = pts
        .windows(2)
        .filter(|p| (p[0].1 > 0.0) != (p[1].1 > 0.0))
        .count();
    let settled = pts.iter().filter(|p| p.0 > 1.5).all(|p| p.1.abs() < 1.0);
    println!("stop from {before:.1} cm/s: lowest speed {min:.2} cm/s, {crossings} zero crossings");
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    let line = [Series {
        points: &series,
        colour: (31, 119, 180),
        label: "forward speed, cm/s",
    }];
    std::fs::write(
        dir.join("stop-overshoot.png"),
        plot_png(&line, 720, 360).unwrap(),
    )
    .unwrap();
    std::fs::write(
        dir.join("stop-overshoot.svg"),
        plot_svg(
            &line,
            720,
            360,
            "Sudden stop from full speed (command 0 at t = 0)",
            "time after the stop command, s",
            "speed, cm/s",
        ),
    )
    .unwrap();
    println!("figure: {}", dir.join("stop-overshoot.png").display());
    assert!(before > 12.0, "full speed reached: {before}");
    assert!(
        min < -0.2 * s.dynamics.max_speed,
        "overshoots backwards: {min}"
    );
    assert!(
        crossings >= 3,
        "rocks back and forth: {crossings} crossings"
    );
    assert!(settled, "settles within 1.5 s");
}

/// Follow-state flips after a sudden stop in front of a standing target, summed over many
/// stops: the brain's Schmitt triggers vs the same thresholds without hysteresis.
fn flips(cfg: Config, trials: u32) -> u32 {
    let s = scenario_with(
        &[
            (Kind::Chaser, 0, [40.0, 100.0, 0.0]),
            (Kind::Target, 4, [100.0, 100.0, 0.0]),
        ],
        false,
    );
    let mut w = world(&s);
    w.set_config(cfg);
    w.override_wheels(1, Some(STOP)).unwrap();
    let mut total = 0;
    for trial in 0..trials {
        w.reset_trial(trial).unwrap();
        w.place(
            0,
            Pose {
                x: 40.0 + f64::from(trial % 5) * 0.37,
                y: 100.0,
                heading: 0.0,
            },
        )
        .unwrap();
        w.override_wheels(0, Some(FULL)).unwrap();
        // Drive at the target until the brain reports "too close", then stop at once:
        // the paper's case, where stop is the right action.
        let mut guard = 0;
        loop {
            w.step();
            let o = w.robots()[0].output().unwrap();
            if o.report.behaviour == Behaviour::Follow && o.report.state % 3 == 0 {
                break;
            }
            guard += 1;
            assert!(guard < 400, "never came too close");
        }
        w.override_wheels(0, Some(STOP)).unwrap();
        let mut last = w.robots()[0].output().unwrap().report.state;
        for _ in 0..63 {
            w.step();
            let st = w.robots()[0].output().unwrap().report.state;
            total += u32::from(st != last);
            last = st;
        }
    }
    total
}

fn without_hysteresis(mut c: Config) -> Config {
    let s = &mut c.sense;
    s.proximity = s.proximity.without_hysteresis();
    s.angle = s.angle.without_hysteresis();
    s.too_close = s.too_close.without_hysteresis();
    s.too_far = s.too_far.without_hysteresis();
    if let SensorModel::Tones(t) = &mut s.model {
        t.detect = t.detect.without_hysteresis();
        t.close = t.close.without_hysteresis();
        t.far = t.far.without_hysteresis();
    }
    c
}

#[test]
fn schmitt_triggers_flip_clearly_less_after_a_stop() {
    // A narrow centre band (left/right beyond ~11.5 deg, back inside ~7 deg) rather than the
    // scenarios' wide one: then the target sits close to the angle thresholds after the stop,
    // the paper's case. With the wide default band (45/25) neither kind of trigger flips in
    // this straight-ahead stop, and E5's stop test measures the default (0.00 vs 0.00 flips
    // per stop in `teachbots reproduce --seed 1`).
    let mut cfg = teachbots_sim::Scenario::builtin("multi-target")
        .unwrap()
        .brain;
    cfg.sense.angle = teachbots_brain::Levels::new(20, 12);
    const TRIALS: u32 = 20;
    let schmitt = flips(cfg, TRIALS);
    let single = flips(without_hysteresis(cfg), TRIALS);
    println!(
        "follow-state flips in the 2 s after {TRIALS} sudden stops: single thresholds {single}, Schmitt triggers {schmitt}"
    );
    assert!(
        single >= 10,
        "the shaking must flip single thresholds: {single}"
    );
    assert!(
        schmitt * 3 <= single,
        "Schmitt {schmitt} vs single {single}"
    );
}

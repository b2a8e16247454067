use teachbots_brain::{FollowAction, FollowState, Level, Lights};
use teachbots_lab::teacher::*;

fn lights(s: FollowState) -> Lights {
    let mut b = Lights::TARGET;
    b |= match s.angle {
        Level::High => Lights::LEFT,
        Level::Low => Lights::RIGHT,
        Level::Ok => 0,
    };
    b |= match s.distance {
        Level::High => Lights::FAR,
        Level::Low => Lights::CLOSE,
        Level::Ok => 0,
    };
    Lights(b)
}

#[test]
fn lights_round_trip_to_states() {
    for i in 0..9 {
        let s = FollowState::from_index(i);
        assert_eq!(state_from_lights(lights(s)), Some(s));
    }
    assert_eq!(state_from_lights(Lights(0)), None);
}

#[test]
fn scripted_is_the_expert() {
    let mut t = Scripted;
    for i in 0..9 {
        let s = FollowState::from_index(i);
        assert_eq!(t.advise(0, lights(s)), Some(s.expert_action()));
    }
}

#[test]
fn human_reacts_late() {
    let p = HumanParams {
        reaction_ms: 400,
        error_rate: 0.0,
        lapses_per_min: 0.0,
        lapse_ms: 0,
    };
    let mut h = SimulatedHuman::new(p, 1);
    let left = lights(FollowState::new(Level::High, Level::Ok));
    let mut first = None;
    for t in (0..2000).step_by(32) {
        if h.advise(t, left) == Some(FollowAction::TurnLeft) && first.is_none() {
            first = Some(t);
        }
    }
    let t = first.expect("responds");
    assert!((400..432).contains(&t), "responded at {t} ms");
}

#[test]
fn human_mistakes_and_lapses_at_their_rates() {
    let p = HumanParams {
        reaction_ms: 0,
        error_rate: 0.25,
        lapses_per_min: 0.0,
        lapse_ms: 0,
    };
    let mut h = SimulatedHuman::new(p, 7);
    // Alternate between two states every step so every step is a fresh response.
    let (a, b) = (
        FollowState::new(Level::High, Level::Ok),
        FollowState::new(Level::Low, Level::Ok),
    );
    let mut wrong = 0;
    let n = 20_000;
    for i in 0..n {
        let s = if i % 2 == 0 { a } else { b };
        if h.advise(i * 32, lights(s)) != Some(s.expert_action()) {
            wrong += 1;
        }
    }
    let rate = f64::from(wrong) / f64::from(n);
    assert!((0.22..0.28).contains(&rate), "wrong-button rate {rate}");

    // Lapses: with 6 lapses a minute of 2 s each the person is away about 20 % of the time,
    // holding a stale button while the lights change.
    let p = HumanParams {
        reaction_ms: 0,
        error_rate: 0.0,
        lapses_per_min: 6.0,
        lapse_ms: 2000,
    };
    let mut h = SimulatedHuman::new(p, 3);
    let mut stale = 0;
    // Over about an hour (some 320 lapses): a few minutes hold too few lapses for a rate.
    let n = 100_000;
    for i in 0..n {
        let s = if (i / 10) % 2 == 0 { a } else { b };
        if h.advise(i * 32, lights(s)) != Some(s.expert_action()) {
            stale += 1;
        }
    }
    let rate = f64::from(stale) / f64::from(n);
    assert!((0.08..0.30).contains(&rate), "stale rate {rate}");
}

#[test]
fn human_corrects_a_wrong_button() {
    // Always wrong at first would never settle; with 50 % errors the person keeps correcting
    // until the right button is held while the lights stay the same.
    let p = HumanParams {
        reaction_ms: 200,
        error_rate: 0.5,
        lapses_per_min: 0.0,
        lapse_ms: 0,
    };
    let mut h = SimulatedHuman::new(p, 11);
    let s = FollowState::new(Level::Ok, Level::High);
    let mut last = None;
    for t in (0..10_000).step_by(32) {
        last = h.advise(t, lights(s));
    }
    assert_eq!(last, Some(FollowAction::Forward));
}

#[test]
fn remote_holds_what_was_pressed() {
    let r = Remote::new();
    let mut loop_side = r.clone();
    assert_eq!(loop_side.advise(0, Lights(0)), None);
    r.press(Some(FollowAction::Stop));
    assert_eq!(loop_side.advise(32, Lights(0)), Some(FollowAction::Stop));
    assert_eq!(
        loop_side.advise(64, Lights(0)),
        Some(FollowAction::Stop),
        "held until changed"
    );
    r.press(None);
    assert_eq!(loop_side.advise(96, Lights(0)), None);
}

#[test]
fn nobody_never_advises() {
    assert_eq!(Nobody.advise(0, Lights(Lights::TARGET)), None);
}

/// Teach in follow-training (with its training target) for up to `secs` with each of the
/// seeds 1..=10, and return the measure `f` of each run, sorted.
fn teach_seeds(
    seeds: u64,
    teacher: teachbots_lab::follow::TeacherKind,
    secs: f64,
    stop_at_criterion: bool,
    f: impl Fn(&teachbots_lab::follow::TeachResult) -> Option<f64>,
) -> Vec<f64> {
    use teachbots_lab::follow::{Arm, teach};
    let ft = teachbots_sim::Scenario::builtin("follow-training").unwrap();
    let lab = teachbots_lab::sections::LabSections::of(&ft).unwrap();
    let mut out: Vec<f64> = (1..=seeds)
        .map(|seed| {
            let arm = Arm {
                scenario: &ft,
                teacher,
                teach_s: secs,
                stop_at_criterion,
                training: Some(lab.training),
                config: None,
            };
            let (r, _) = teach(&arm, lab.teacher, seed, None).unwrap();
            f(&r).unwrap_or(f64::INFINITY)
        })
        .collect();
    out.sort_by(f64::total_cmp);
    out
}

/// The median of sorted values (the mean of the two middle ones for an even count).
fn median(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    assert!(n > 0 && sorted.is_sorted_by(|a, b| a.total_cmp(b).is_le()));
    if n % 2 == 1 {
        sorted[n / 2]
    } else {
        (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0
    }
}

#[test]
fn the_median_of_ten_is_the_mean_of_the_middle_two() {
    let v: Vec<f64> = (1..=10).map(f64::from).collect();
    assert_eq!(median(&v), 5.5);
    assert_eq!(median(&v[..9]), 5.0);
}

/// follow-training with the lab's training target motion: the scripted teacher's chaser meets
/// all nine follow states within two minutes in at least 9 seeds of 10, typically within a
/// minute (measured: median 52 s, all 10 within 77 s).
#[test]
fn follow_training_shows_every_state() {
    use teachbots_lab::follow::TeacherKind;
    let times = teach_seeds(10, TeacherKind::Scripted, 120.0, false, |r| r.all_met_s);
    println!("seconds until all 9 states were met, 10 seeds: {times:?}");
    assert!(
        times[8].is_finite(),
        "fewer than 9 seeds met all states: {times:?}"
    );
    assert!(
        median(&times) < 90.0,
        "median {}: {times:?}",
        median(&times)
    );
}

/// The number: with the scripted teacher the follow criterion (greedy policy = the
/// expert's in all 9 states) is reached within 2 simulated minutes. Asserted for the median of
/// 20 seeds, and every seed within 5 minutes. Ten seeds are too few for a median this close to
/// the limit: seeds 1..=10 gave 109 s before the one seed scheme and 122 s after it (the same
/// teaching, other draws). Measured at this commit: median 115 s, max 167 s.
#[test]
fn scripted_teacher_reaches_the_criterion_within_two_minutes() {
    use teachbots_lab::follow::TeacherKind;
    let times = teach_seeds(20, TeacherKind::Scripted, 300.0, true, |r| r.criterion_s);
    println!("seconds to the criterion, 20 seeds: {times:?}");
    assert!(median(&times) <= 120.0, "median above 2 min: {times:?}");
    assert!(times[19].is_finite(), "a seed missed 5 min: {times:?}");
}

/// The other number: with the simulated human (400 ms reaction, 10 % wrong buttons,
/// lapses) the criterion is reached within 5 simulated minutes. Asserted for the median of 10
/// seeds, and at least 8 of them within 10 minutes (measured at this commit: median 223 s,
/// max 416 s).
#[test]
fn simulated_human_reaches_the_criterion_within_five_minutes() {
    use teachbots_lab::follow::TeacherKind;
    let times = teach_seeds(10, TeacherKind::SimulatedHuman, 600.0, true, |r| {
        r.criterion_s
    });
    println!("seconds to the criterion, simulated human, 10 seeds: {times:?}");
    assert!(median(&times) <= 300.0, "median above 5 min: {times:?}");
    assert!(
        times[7].is_finite(),
        "fewer than 8 seeds within 10 min: {times:?}"
    );
}

use proptest::prelude::*;
use teachbots_brain::*;

const CFG: Config = DEFAULT_CONFIG;

fn cal() -> LocatorCal {
    match CFG.sense.model {
        SensorModel::Pair(c) => c,
        SensorModel::Tones(_) => unreachable!(),
    }
}

/// A channel from a transmitter at distance `dist` cm and bearing `bearing_deg` from the
/// heading (positive = left), as the receiver pair hears it.
fn channel(carrier: u8, dist: f64, bearing_deg: f64, payload: Option<Payload>) -> IrChannel {
    let c = cal();
    let d = f64::from(c.half_sep);
    let b = bearing_deg.to_radians();
    // Heading along +y, receiver 1 (left) at (-d, 0), receiver 2 (right) at (+d, 0).
    let (x, y) = (-dist * b.sin(), dist * b.cos());
    let l1 = (x + d).powi(2) + y * y;
    let l2 = (x - d).powi(2) + y * y;
    let k = f64::from(c.k);
    IrChannel {
        carrier,
        strength: [(k / l1).round() as u32, (k / l2).round() as u32, 0],
        payload,
    }
}

fn raw(channels: &[IrChannel]) -> Raw {
    let mut r = Raw::default();
    for c in channels {
        r.ir.push(*c).unwrap();
    }
    r
}

fn expert_chaser(id: u8) -> ChaserBrain {
    let mut follow = FollowTable::zeroed();
    for s in 0..9 {
        follow
            .set(s, FollowState::from_index(s).expert_action().index(), 200)
            .unwrap();
    }
    ChaserBrain::new(id, AvoidTable::zeroed(), follow)
}

#[test]
fn ram_budget() {
    println!(
        "chaser brain RAM: ChaserBrain {} B + XorShift32 {} B = {} B (budget {} B); TargetBrain {} B",
        core::mem::size_of::<ChaserBrain>(),
        core::mem::size_of::<XorShift32>(),
        CHASER_RAM_BYTES,
        RAM_BUDGET_BYTES,
        core::mem::size_of::<TargetBrain>()
    );
    // Checked when the test compiles (and again in the crate itself, for every build).
    const { assert!(core::mem::size_of::<ChaserBrain>() + core::mem::size_of::<XorShift32>() <= 128) };
    assert_eq!(CHASER_RAM_BYTES, core::mem::size_of::<ChaserBrain>() + 4);
}

/// The RAM figure counts the readings a step is handed too (`Raw`, 133 B on the AVR), not
/// only the brain's own state.
#[test]
fn the_ram_figure_counts_the_readings() {
    use teachbots_brain::{CHASER_STEP_RAM_BYTES_AVR, RAW_BYTES, RAW_BYTES_AVR, Raw};
    println!(
        "Raw: {RAW_BYTES} B here, {RAW_BYTES_AVR} B on the AVR; a chaser step on the AVR: {CHASER_STEP_RAM_BYTES_AVR} B"
    );
    assert_eq!(RAW_BYTES, core::mem::size_of::<Raw>());
    // On the AVR nothing is padded: the sum of the fields (see the constant's doc for the
    // measurement with -Z print-type-sizes).
    let channel =
        1 + core::mem::size_of::<[u32; 3]>() + 1 + core::mem::size_of::<teachbots_brain::Payload>();
    assert_eq!(
        RAW_BYTES_AVR,
        4 + teachbots_brain::sense::MAX_CHANNELS * channel + 1
    );
    assert_eq!(RAW_BYTES_AVR, 133);
    assert_eq!(CHASER_STEP_RAM_BYTES_AVR, CHASER_RAM_BYTES + 133);
}

#[test]
fn chaser_turns_towards_target_and_lights_show_it() {
    let mut c = expert_chaser(0);
    let mut rng = XorShift32::new(1);
    let out = c.step(
        0,
        &raw(&[channel(4, 25.0, 40.0, None)]),
        None,
        &CFG,
        &mut rng,
    );
    assert_eq!(out.report.behaviour, Behaviour::Follow);
    assert_eq!(
        FollowAction::from_index(out.report.action.into()),
        Some(FollowAction::TurnLeft)
    );
    assert!(out.lights.is_on(Lights::LEFT) && out.lights.is_on(Lights::TARGET));
    assert!(out.motor.left < 0 && out.motor.right > 0);
    let out = c.step(
        32,
        &raw(&[channel(4, 25.0, -40.0, None)]),
        None,
        &CFG,
        &mut rng,
    );
    assert!(out.lights.is_on(Lights::RIGHT));
    assert!(out.motor.left > 0 && out.motor.right < 0);
    let out = c.step(
        64,
        &raw(&[channel(4, 80.0, 0.0, None)]),
        None,
        &CFG,
        &mut rng,
    );
    assert!(out.lights.is_on(Lights::FAR));
    assert_eq!(
        out.motor,
        MotorCommand {
            left: 100,
            right: 100
        }
    );
    let out = c.step(
        96,
        &raw(&[channel(4, 10.0, 0.0, None)]),
        None,
        &CFG,
        &mut rng,
    );
    assert!(out.lights.is_on(Lights::CLOSE));
    assert_eq!(out.motor, MotorCommand::default());
}

#[test]
fn no_target_means_avoidance() {
    let mut c = expert_chaser(0);
    let mut rng = XorShift32::new(1);
    // A carrier that is not a target (another chaser, ID 1) is not followed.
    let out = c.step(
        0,
        &raw(&[channel(1, 25.0, 0.0, None)]),
        None,
        &CFG,
        &mut rng,
    );
    assert_eq!(out.report.behaviour, Behaviour::Avoid);
}

#[test]
fn capture_after_hold_then_others_ignore_it() {
    let mut c = expert_chaser(0);
    let mut rng = XorShift32::new(1);
    let goal = raw(&[channel(5, 25.0, 0.0, None)]);
    let mut captured_at = None;
    for t in 0..200_u32 {
        let out = c.step(t * 32, &goal, None, &CFG, &mut rng);
        if let Some(id) = out.report.captured {
            assert_eq!(id, 5);
            captured_at = Some(t * 32);
            break;
        }
    }
    let at = captured_at.expect("captured");
    assert!(
        (2000..2100).contains(&at),
        "captured at {at} ms, hold is 2000 ms"
    );
    let out = c.step(at + 32, &goal, None, &CFG, &mut rng);
    assert_eq!(
        out.payload,
        Payload {
            from: 0,
            captive: 5
        }
    );
    assert_eq!(
        out.report.behaviour,
        Behaviour::Avoid,
        "own captive is not chased again"
    );

    // Another chaser hears the capturer's payload and ignores target 5, but follows 6.
    let mut other = expert_chaser(1);
    let heard = raw(&[
        channel(0, 60.0, 10.0, Some(out.payload)),
        channel(5, 20.0, 0.0, None),
        channel(6, 50.0, 20.0, None),
    ]);
    let o = other.step(0, &heard, None, &CFG, &mut rng);
    assert_eq!(o.report.behaviour, Behaviour::Follow);
    assert!(other.known_captured() & (1 << 5) != 0);
    // It locked on to 6 even though 5 is louder.
    let o2 = other.step(
        32,
        &raw(&[channel(5, 20.0, 0.0, None), channel(6, 50.0, 20.0, None)]),
        None,
        &CFG,
        &mut rng,
    );
    assert!(
        o2.lights.is_on(Lights::FAR) || o2.lights.is_on(Lights::LEFT),
        "following 6 (far-ish, left)"
    );
}

#[test]
fn target_stops_when_captured_and_says_so() {
    let mut t = TargetBrain::new(5, AvoidTable::zeroed());
    let mut rng = XorShift32::new(1);
    let free = t.step(0, &Raw::default(), &CFG, &mut rng);
    assert_eq!(free.payload, Payload::plain(5));
    let caught = raw(&[channel(
        0,
        20.0,
        0.0,
        Some(Payload {
            from: 0,
            captive: 5,
        }),
    )]);
    let out = t.step(32, &caught, &CFG, &mut rng);
    assert_eq!(out.report.behaviour, Behaviour::Captured);
    assert_eq!(out.motor, MotorCommand::default());
    assert_eq!(
        out.payload,
        Payload {
            from: 5,
            captive: 5
        }
    );
    assert_eq!(t.captured_by(), 0);
    // A chaser that only hears the captured target itself learns that it is taken.
    let mut c = expert_chaser(2);
    let o = c.step(
        0,
        &raw(&[channel(5, 25.0, 0.0, Some(out.payload))]),
        None,
        &CFG,
        &mut rng,
    );
    assert_eq!(o.report.behaviour, Behaviour::Avoid);
}

/// A chaser with empty tables learning to follow, its RNG, and the raw readings of a target
/// 25 cm away on the left (40 deg) and straight ahead.
fn learning_chaser() -> (ChaserBrain, XorShift32, Raw, Raw) {
    let mut c = ChaserBrain::new(0, AvoidTable::zeroed(), FollowTable::zeroed());
    c.mode = Mode {
        learn_avoid: false,
        learn_follow: true,
    };
    let left = raw(&[channel(4, 25.0, 40.0, None)]);
    let goal = raw(&[channel(4, 25.0, 0.0, None)]);
    (c, XorShift32::new(9), left, goal)
}

#[test]
fn teacher_advice_is_executed_and_learned() {
    let (mut c, mut rng, left, goal) = learning_chaser();
    let out = c.step(0, &left, Some(FollowAction::TurnLeft), &CFG, &mut rng);
    assert!(out.report.advised);
    assert_eq!(out.report.action, FollowAction::TurnLeft.index() as u8);
    // The turn brought the target to the centre: reward 2 (state weight 0) for (left/ok, TurnLeft).
    let out = c.step(32, &goal, Some(FollowAction::Forward), &CFG, &mut rng);
    assert_eq!(out.report.reward, Some(2));
    let s = FollowState::new(Level::High, Level::Ok).index();
    assert_eq!(
        c.follow_table().get(s, FollowAction::TurnLeft.index()),
        Some(2)
    );
}

/// A button the teacher changes while the state stays (a corrected slip, or a late answer
/// replacing a stale button) made no transition, so it teaches nothing; the new button is
/// then learned from the transition it makes.
#[test]
fn a_segment_the_teacher_cuts_short_teaches_nothing() {
    let (mut c, mut rng, left, goal) = learning_chaser();
    let s = FollowState::new(Level::High, Level::Ok).index();
    let mut t = 0;
    // The wrong button, held past the grace (so it is not a re-label of the segment).
    for _ in 0..=CFG.advice_grace_steps {
        let out = c.step(t, &left, Some(FollowAction::Forward), &CFG, &mut rng);
        assert_eq!(out.report.reward, None);
        t += 32;
    }
    let out = c.step(t, &left, Some(FollowAction::TurnLeft), &CFG, &mut rng);
    assert_eq!(
        out.report.reward, None,
        "the cut-short segment is not rewarded"
    );
    assert_eq!(out.report.action, FollowAction::TurnLeft.index() as u8);
    assert_eq!(
        c.follow_table().get(s, FollowAction::Forward.index()),
        Some(0)
    );
    let out = c.step(t + 32, &goal, Some(FollowAction::Forward), &CFG, &mut rng);
    assert_eq!(out.report.reward, Some(2));
    assert_eq!(
        c.follow_table().get(s, FollowAction::TurnLeft.index()),
        Some(2)
    );
    assert_eq!(
        c.follow_table().get(s, FollowAction::Forward.index()),
        Some(0)
    );
}

/// A jump of the world (a robot picked up and set down) is no transition: after
/// `interrupt`, the segment in progress is not rewarded, and the button still held counts as
/// carried over in the state seen after the jump.
#[test]
fn an_interrupted_segment_teaches_nothing() {
    let (mut c, mut rng, left, goal) = learning_chaser();
    let turn = Some(FollowAction::TurnLeft);
    let s_left = FollowState::new(Level::High, Level::Ok).index();
    let s_goal = FollowState::new(Level::Ok, Level::Ok).index();
    c.step(0, &left, turn, &CFG, &mut rng);
    c.interrupt();
    let out = c.step(32, &goal, turn, &CFG, &mut rng);
    assert_eq!(out.report.reward, None, "the jump is not rewarded");
    assert_eq!(
        c.follow_table().get(s_left, FollowAction::TurnLeft.index()),
        Some(0)
    );
    // The button held over the jump is not the teacher's answer to the new state either.
    let out = c.step(64, &left, turn, &CFG, &mut rng);
    assert_eq!(out.report.reward, None);
    assert_eq!(
        c.follow_table().get(s_goal, FollowAction::TurnLeft.index()),
        Some(0)
    );
}

#[test]
fn avoidance_learns_by_itself() {
    // A robot that keeps meeting a wall on its front-left learns to turn right there, and to
    // drive forward in the open.
    let mut c = ChaserBrain::new(0, AvoidTable::zeroed(), FollowTable::zeroed());
    c.mode = Mode {
        learn_avoid: true,
        learn_follow: false,
    };
    let mut rng = XorShift32::new(4);
    let mut world = XorShift32::new(8);
    let mut blocked = false;
    for t in 0..20_000_u32 {
        let mut r = Raw::default();
        if blocked {
            r.distance = [200, 40, 0, 0];
        }
        let out = c.step(t * 32, &r, None, &CFG, &mut rng);
        let a = AvoidAction::from_index(out.report.action.into()).unwrap();
        blocked = match (blocked, a) {
            (true, AvoidAction::TurnRight) => false,
            (true, _) => true,
            (false, AvoidAction::Forward) => world.below(100) == 0,
            (false, _) => false,
        };
    }
    let t = c.avoid_table();
    let fl = AvoidState::from_sensors(true, false, false, false).index();
    assert_eq!(
        t.greedy(fl),
        AvoidAction::TurnRight.index(),
        "{:?}",
        t.row(fl)
    );
    assert_eq!(t.greedy(0), AvoidAction::Forward.index(), "{:?}", t.row(0));
}

#[test]
fn tone_model_gives_the_same_follow_states() {
    let tones = ToneCal {
        detect: Levels::new(400, 300),
        close: Levels::new(5000, 4000),
        far: Levels::new(1000, 1300),
    };
    let mut cfg = CFG;
    cfg.sense.model = SensorModel::Tones(tones);
    let mut c = expert_chaser(0);
    let mut rng = XorShift32::new(1);
    let ch = |s: [u32; 3]| {
        raw(&[IrChannel {
            carrier: 4,
            strength: s,
            payload: None,
        }])
    };
    let st = |o: Output| FollowState::from_index(o.report.state.into());
    // Only the left (or left + middle) detector fires → target to the left.
    let o = c.step(0, &ch([2000, 900, 100]), None, &cfg, &mut rng);
    assert_eq!(st(o).angle, Level::High);
    // All three → centred; strong average → too close.
    let o = c.step(32, &ch([9000, 9000, 9000]), None, &cfg, &mut rng);
    assert_eq!(st(o), FollowState::new(Level::Ok, Level::Low));
    // Right only, weak → right and too far.
    let o = c.step(64, &ch([0, 0, 900]), None, &cfg, &mut rng);
    assert_eq!(st(o), FollowState::new(Level::Low, Level::High));
    // Nothing fires → not in view.
    let o = c.step(96, &ch([10, 10, 10]), None, &cfg, &mut rng);
    assert_eq!(o.report.behaviour, Behaviour::Avoid);
}

fn arb_channel() -> impl Strategy<Value = IrChannel> {
    (any::<u8>(), any::<[u32; 3]>(), any::<Option<(u8, u8)>>()).prop_map(
        |(carrier, strength, p)| IrChannel {
            carrier,
            strength,
            payload: p.map(|(from, captive)| Payload { from, captive }),
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2_000))]
    /// Any readings, advice, time, mode and tables: the brain never panics and its outputs stay
    /// in range.
    #[test]
    fn any_input_is_safe(
        steps in prop::collection::vec((any::<[u8; 4]>(), prop::collection::vec(arb_channel(), 0..10),
                                        any::<Option<u8>>(), any::<u32>()), 1..40),
        id: u8, learn: (bool, bool), tones: bool, seed: u32, rows in any::<[[u8; 4]; 9]>(),
    ) {
        let mut cfg = CFG;
        if tones {
            cfg.sense.model = SensorModel::Tones(ToneCal {
                detect: Levels::new(400, 300), close: Levels::new(5000, 4000), far: Levels::new(1000, 1300) });
        }
        let mut c = ChaserBrain::new(id, AvoidTable::zeroed(), FollowTable::from_rows(rows));
        c.mode = Mode { learn_avoid: learn.0, learn_follow: learn.1 };
        let mut t = TargetBrain::new(id, AvoidTable::zeroed());
        t.mode = c.mode;
        let mut rng = XorShift32::new(seed);
        for (dist, chans, advice, now) in steps {
            let mut r = Raw { distance: dist, ..Raw::default() };
            for ch in chans { let _ = r.ir.push(ch); }
            let o = c.step(now, &r, advice.and_then(|a| FollowAction::from_index(a.into())), &cfg, &mut rng);
            prop_assert!((-100..=100).contains(&o.motor.left) && (-100..=100).contains(&o.motor.right));
            let _ = t.step(now, &r, &cfg, &mut rng);
        }
        prop_assert!(c.follow_table().rows().iter().flatten().all(|&q| q <= Q_MAX));
    }
}

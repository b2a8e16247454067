use teachbots_brain::{
    AvoidTable, Behaviour, FollowTable, Lights, Mode, MotorCommand, Output, Payload, Report,
};
use teachbots_sim::{
    ControlInput, Controller, ExternalController, Observe, Scenario, StepHooks, Until, World,
};

/// An external controller that drives straight on and announces a capture it never made.
#[derive(Clone, Debug)]
struct Puppet {
    id: u8,
    table: AvoidTable,
    steps: u32,
}

impl ExternalController for Puppet {
    fn control_step(&mut self, input: ControlInput<'_>) -> Output {
        self.steps += 1;
        assert!(input.now_ms > 0);
        Output {
            motor: MotorCommand {
                left: 60,
                right: 60,
            },
            lights: Lights(Lights::TARGET),
            payload: Payload {
                from: self.id,
                captive: 5,
            },
            report: Report {
                behaviour: Behaviour::Avoid,
                state: 0,
                action: 2,
                advised: false,
                reward: None,
                captured: None,
            },
        }
    }
    fn reset_episode(&mut self) {}
    fn mode(&self) -> Mode {
        Mode::TEST
    }
    fn set_mode(&mut self, _mode: Mode) {}
    fn avoid_table(&self) -> &AvoidTable {
        &self.table
    }
    fn follow_table(&self) -> Option<&FollowTable> {
        None
    }
    fn load_tables(&mut self, avoid: AvoidTable, _follow: Option<FollowTable>) {
        self.table = avoid;
    }
    fn describe(&self) -> String {
        "puppet".into()
    }
}

/// An external controller in a robot's slot decides everything the robot does: its wheels
/// move it, the others hear its payload, and no brain of the robot's own runs beside it.
#[test]
fn an_external_controller_drives_the_robot_and_is_heard() {
    let s = Scenario::builtin("follow-training").unwrap();
    let mut w = World::new(&s).unwrap();
    let chaser = 0;
    let id = w.robots()[chaser].id();
    let old = w
        .set_controller(
            chaser,
            Controller::External(Box::new(Puppet {
                id,
                table: AvoidTable::zeroed(),
                steps: 0,
            })),
        )
        .unwrap();
    assert!(matches!(old, Controller::Onboard(_)));
    assert!(w.robots()[chaser].brain().is_none(), "no shadow brain");
    let start = w.robots()[chaser].position();
    w.run(Until::Seconds(1.0), ()).unwrap();
    let r = &w.robots()[chaser];
    assert!(
        (r.position() - start).len() > 3.0,
        "the puppet's wheels moved it"
    );
    assert_eq!(r.output().map(|o| o.payload.captive), Some(5));
    assert_eq!(w.external::<Puppet>(chaser).map(|p| p.steps), Some(32));
    // The target hears the chaser's carrier with the puppet's payload.
    let heard = w.robots()[1]
        .raw()
        .ir
        .channels()
        .iter()
        .any(|c| c.carrier == id && c.payload.map(|p| p.captive) == Some(5));
    assert!(heard, "the others hear what the controller sends");
    // A cloned world gets its own copy of the controller.
    let mut c = w.clone();
    c.step();
    assert_eq!(c.external::<Puppet>(chaser).map(|p| p.steps), Some(33));
    assert_eq!(w.external::<Puppet>(chaser).map(|p| p.steps), Some(32));
}

/// Hooks run around every step, and `finished` ends a run.
#[test]
fn step_hooks_run_before_and_after_each_step() {
    struct Count {
        pre: u64,
        post: u64,
    }
    impl StepHooks for Count {
        fn pre_step(&mut self, w: &mut World) -> Result<(), teachbots_sim::SimError> {
            assert_eq!(w.steps(), self.pre);
            self.pre += 1;
            Ok(())
        }
        fn post_step(&mut self, w: &mut World) -> Result<(), teachbots_sim::SimError> {
            self.post += 1;
            assert_eq!(w.steps(), self.post);
            Ok(())
        }
        fn finished(&self, w: &World) -> bool {
            w.time_ms() >= 320
        }
    }
    let s = Scenario::builtin("open").unwrap();
    let mut w = World::new(&s).unwrap();
    let mut h = Count { pre: 0, post: 0 };
    let ran = w.run(Until::Steps(1000), &mut h).unwrap();
    assert_eq!((ran.steps, ran.finished), (10, true));
    assert_eq!((h.pre, h.post), (10, 10));
    // Composed hooks: both run, either ends the run; an observer sees every step.
    let mut seen = 0;
    let ran = w
        .run(
            Until::Seconds(2.0),
            (Count { pre: 10, post: 10 }, Observe(|_: &World| seen += 1)),
        )
        .unwrap();
    assert_eq!((ran.steps, ran.finished, seen), (1, true, 1));
}

/// A duration in seconds becomes steps by one rule: to the nearest millisecond, then up to
/// whole control steps.
#[test]
fn seconds_round_up_to_whole_steps() {
    let s = Scenario::builtin("open").unwrap();
    let mut w = World::new(&s).unwrap();
    assert_eq!(w.step_ms(), 32);
    assert_eq!(w.steps_for(300.0), 9_375);
    assert_eq!(w.steps_for(0.032), 1);
    assert_eq!(w.steps_for(0.033), 2);
    assert_eq!(w.steps_for(0.0324), 1, "to the nearest millisecond first");
    assert_eq!(w.steps_for(0.0), 0);
    assert_eq!(w.steps_for(-1.0), 0);
    assert_eq!(w.steps_for(f64::NAN), 0);
    let ran = w.run(Until::Seconds(1.0), ()).unwrap();
    assert_eq!((ran.steps, w.time_ms(), ran.finished), (32, 1024, false));
    // Until::Finished stops at its limit when targets remain.
    let ran = w.run(Until::Finished(0.1), ()).unwrap();
    assert_eq!((ran.steps, ran.finished), (4, false));
}

/// A wrapper of a chaser brain states only its step, its description and the brain: mode,
/// tables and episode resets pass through to the brain by default.
#[test]
fn a_brain_wrapper_needs_only_its_step() {
    #[derive(Clone, Debug)]
    struct Wrap(teachbots_brain::ChaserBrain);
    impl ExternalController for Wrap {
        fn control_step(&mut self, i: ControlInput<'_>) -> Output {
            self.0.step(i.now_ms, i.raw, i.advice, i.config, i.rng)
        }
        fn describe(&self) -> String {
            "a wrapped brain".into()
        }
        fn brain(&self) -> Option<&teachbots_brain::ChaserBrain> {
            Some(&self.0)
        }
        fn brain_mut(&mut self) -> Option<&mut teachbots_brain::ChaserBrain> {
            Some(&mut self.0)
        }
    }
    let s = Scenario::builtin("multi-target").unwrap();
    let mut w = World::new(&s).unwrap();
    let i = (0..w.robots().len())
        .find(|&i| w.robots()[i].chaser().is_some())
        .unwrap();
    let brain = *w.robots()[i].chaser().unwrap();
    w.set_controller(i, Controller::External(Box::new(Wrap(brain))))
        .unwrap();
    let table = teachbots_sim::tables::hand_avoid_table();
    w.set_tables(i, table, None).unwrap();
    w.set_mode(i, Mode::TEST).unwrap();
    let wrap = w.external::<Wrap>(i).unwrap();
    assert_eq!(wrap.0.avoid_table(), &table);
    assert_eq!(wrap.0.follow_table(), brain.follow_table(), "follow kept");
    assert_eq!(w.robots()[i].avoid_table(), &table);
    w.run(Until::Seconds(1.0), ()).unwrap();
}

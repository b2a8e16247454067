//! A robot at the other end of a serial line as the pupil of the lab's teaching session
//! ([`teachbots_lab::lesson::Lesson`]): `teachbots robot teach` keeps its figures by the very
//! rules (the lab's [`Tally`](teachbots_lab::lesson::Tally)) that E3 and the teaching page use.
//!
//! What the host knows of the robot is what the protocol carries: the report of its latest
//! control step (`get-state`: step number, mode, behaviour, state, action, reward, lights,
//! wheels) and its tables (`read-tables`). So one [`Pupil::step`] is: send the button if it
//! changed (`advise`; the robot acts on it at its next control step), ask for the state until
//! the robot's step counter has moved on (the robot keeps its own 32 ms clock), and read the
//! follow table when it may have changed.
//!
//! * **Time** is the robot's: a report of step `k` is at `(k + 1) × 32` ms, the simulated time
//!   after that step in `teachbots emulate` (whose firmware counts its steps from the world's
//!   first). An observation covers every step since the one seen before, so the tally's
//!   taught time counts all of them.
//! * **The follow table changes** only at a step that reports a follow reward (the brain
//!   learns from a finished segment and reports its reward in that step): it is read then, so
//!   the criterion is checked on every change. When steps went unseen while the robot
//!   learned (a line too slow to ask every 32 ms: at 9600 baud a `get-state` round trip takes
//!   about one step and `read-tables` about three), the table is not known for that
//!   observation and is read again at most once a simulated second; a criterion reached in
//!   an unseen step is then seen up to a second late.
//! * **Rewards** of unseen steps are not in the state reports, so they are not counted:
//!   [`LinkPupil::unseen_steps`] says how many steps went unseen. Over `teachbots emulate`'s
//!   pseudo-terminal the host sees every step, and the figures are the lab's exactly (a test
//!   steps an emulated robot in lock step and compares with the same session run in the
//!   simulator).

use std::io::{Read, Write};
use std::time::{Duration, Instant};

use anyhow::{Context as _, bail};
use teachbots_brain::{
    Behaviour, FollowAction, FollowTable, Lights, Mode, Output, Payload, Report,
};
use teachbots_chip::STEP_MS;
use teachbots_lab::lesson::{Pupil, Seen};
use teachbots_link::client::Client;
use teachbots_link::wire::StateReport;

/// How long a step may take before the robot counts as stopped (its step counter stands).
const STALLED: Duration = Duration::from_secs(2);

/// A robot over a serial link, as a teaching session's pupil.
#[derive(Debug)]
pub struct LinkPupil<'a, T> {
    client: &'a mut Client<T>,
    robot_id: u8,
    /// The report of the latest step seen.
    last: StateReport,
    /// The follow table as last read, and when (ms).
    table: FollowTable,
    table_ms: u64,
    /// Whether the table may have changed since it was read (unseen learning steps).
    table_stale: bool,
    /// The button in force on the robot (as last sent).
    sent: Option<FollowAction>,
    unseen: u64,
    /// The wait between two state requests that found no new step.
    poll: Duration,
}

/// The robot's time after its control step `step`, ms.
fn after_step_ms(step: u32) -> u64 {
    (u64::from(step) + 1) * u64::from(STEP_MS)
}

impl<'a, T: Read + Write> LinkPupil<'a, T> {
    /// Take the robot on `client` as the pupil: who it is, its latest step and its tables.
    pub fn connect(client: &'a mut Client<T>) -> anyhow::Result<Self> {
        let info = client.hello()?;
        let last = client.state()?;
        let (_, table) = client.read_tables()?.tables();
        Ok(Self {
            client,
            robot_id: info.robot_id,
            table_ms: after_step_ms(last.step),
            last,
            table,
            table_stale: false,
            sent: None,
            unseen: 0,
            poll: Duration::from_millis(2),
        })
    }

    /// The robot's ID.
    pub fn robot_id(&self) -> u8 {
        self.robot_id
    }

    /// The report of the latest step seen.
    pub fn report(&self) -> &StateReport {
        &self.last
    }

    /// Control steps of the robot that no state report was read of (their time is in the
    /// tally, their rewards are not).
    pub fn unseen_steps(&self) -> u64 {
        self.unseen
    }

    /// Withdraw the advice (at the end of a session, so the robot is not left steered).
    pub fn release(&mut self) -> anyhow::Result<()> {
        self.client.advise(None, 0)?;
        self.sent = None;
        Ok(())
    }

    /// Ask for the state until the robot reports a step after `self.last`.
    fn next_report(&mut self) -> anyhow::Result<StateReport> {
        let since = Instant::now();
        loop {
            let s = self.client.state()?;
            if s.step != self.last.step {
                return Ok(s);
            }
            if since.elapsed() > STALLED {
                bail!(
                    "the robot's step counter stayed at {} for {} s: is it running?",
                    s.step,
                    STALLED.as_secs()
                );
            }
            std::thread::sleep(self.poll);
        }
    }
}

/// What the brain reported in a step, as the robot's state report carries it (its IR payload
/// is not in the report: the robot's plain ID stands for it).
fn output_of(s: &StateReport, id: u8) -> Output {
    Output {
        motor: s.motor,
        lights: s.lights,
        payload: Payload::plain(id),
        report: Report {
            behaviour: s.behaviour,
            state: s.state,
            action: s.action,
            advised: s.advised,
            reward: s.reward,
            captured: s.captured,
        },
    }
}

impl<T: Read + Write> Pupil for LinkPupil<'_, T> {
    type Error = anyhow::Error;

    fn now_ms(&self) -> u64 {
        after_step_ms(self.last.step)
    }

    fn lights(&self) -> Lights {
        self.last.lights
    }

    fn learning(&self) -> bool {
        self.last.mode.learn_follow
    }

    fn set_learning(&mut self, learning: bool) -> anyhow::Result<()> {
        let mode = if learning {
            Mode::LEARN_FOLLOW
        } else {
            Mode::TEST
        };
        self.client.set_mode(mode).context("set-mode")?;
        // From the robot's next step on; the next report says so too.
        self.last.mode = mode;
        Ok(())
    }

    fn table(&self) -> Option<FollowTable> {
        (!self.table_stale).then_some(self.table)
    }

    fn step(&mut self, button: Option<FollowAction>) -> anyhow::Result<Seen> {
        if button != self.sent {
            self.client.advise(button, 0)?;
            self.sent = button;
        }
        let s = self.next_report()?;
        let gap = u64::from(s.step.wrapping_sub(self.last.step)).max(1);
        self.unseen += gap - 1;
        let t_ms = after_step_ms(s.step);
        let learned = s.behaviour == Behaviour::Follow && s.reward.is_some();
        // Unseen steps while learning may have changed the table.
        if gap > 1 && (s.mode.learn_follow || self.last.mode.learn_follow) {
            self.table_stale = true;
        }
        if learned || (self.table_stale && t_ms >= self.table_ms + 1000) {
            self.table = self.client.read_tables()?.tables().1;
            self.table_ms = t_ms;
            self.table_stale = false;
        }
        self.last = s;
        Ok(Seen {
            t_ms,
            step_ms: (gap * u64::from(STEP_MS)) as u32,
            button: self.sent,
            learning: s.mode.learn_follow,
            output: Some(output_of(&s, self.robot_id)),
            table: self.table(),
        })
    }
}

#[cfg(test)]
mod tests {
    use std::collections::VecDeque;
    use std::io;

    use teachbots_chip::{ChipController, HostChip, MemEeprom, SerialRobot};
    use teachbots_lab::lesson::{Lesson, PutInSlot, SimPupil, initial_follow};
    use teachbots_lab::sections::LabSections;
    use teachbots_lab::teacher::Scripted;
    use teachbots_link::wire::{Message, Receiver, TableImage};
    use teachbots_onboard::brains::TeachChaser;
    use teachbots_sim::{Controller, Scenario, World};

    use super::*;
    use crate::emulate::{ChipHost, chip_host};

    /// `teachbots emulate`'s host (the robot program in the world's chaser) behind an in-memory line that steps the robot
    /// `steps_per_poll` times whenever a `get-state` request arrives (before answering it):
    /// the robot's clock in lock step with the host's questions, so a run repeats exactly.
    struct LockStep {
        host: ChipHost,
        peek: Receiver,
        out: VecDeque<u8>,
        steps_per_poll: u32,
    }

    impl LockStep {
        fn new(host: ChipHost, steps_per_poll: u32) -> Self {
            Self {
                host,
                peek: Receiver::new(),
                out: VecDeque::new(),
                steps_per_poll,
            }
        }
    }

    impl Write for LockStep {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            let mut out = Vec::new();
            for &b in buf {
                if let Some(Ok(f)) = self.peek.push(b) {
                    if f.msg == Message::GetState {
                        for _ in 0..self.steps_per_poll {
                            self.host.control_step();
                        }
                    }
                }
                self.host.receive(&[b], &mut out);
            }
            self.out.extend(out);
            Ok(buf.len())
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    impl Read for LockStep {
        fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
            let n = buf.len().min(self.out.len());
            for (d, s) in buf.iter_mut().zip(self.out.drain(..n)) {
                *d = s;
            }
            Ok(n)
        }
    }

    /// The small random follow table a session of `s` starts from (the world's own is the
    /// expert's, which meets the criterion at once).
    fn start_table(s: &Scenario) -> FollowTable {
        initial_follow(s.seed, 0)
    }

    /// The robot program of `teachbots emulate` in `s`, starting from [`start_table`].
    fn emulated(s: &Scenario, steps_per_poll: u32) -> Client<LockStep> {
        let tables = teachbots_tables::Tables {
            avoid: None,
            follow: Some(start_table(s)),
            note: String::new(),
        };
        let (host, _) = chip_host(s, Some(&tables), None, None).unwrap();
        Client::new(LockStep::new(host, steps_per_poll))
    }

    /// The same teaching as a simulated session: the same robot program (the host build
    /// of the image for teaching) in the world's chaser, taught by the lab over its UART as
    /// `robot teach` teaches it (advice and modes as requests, not buttons), the training
    /// target for a person, two steps in test mode (the host's first step and the one the
    /// link's connect asked for), then learning.
    fn simulated(s: &Scenario) -> Lesson<SimPupil> {
        let training = LabSections::of(s).unwrap().training.for_a_person();
        let start = start_table(s);
        let put = move |w: &mut World, i: usize| -> anyhow::Result<()> {
            let img = TableImage::of(w.robot(i)?.avoid_table(), &start);
            let chip = HostChip::<TeachChaser>::new(MemEeprom::with_tables(&img));
            let c = ChipController::fitted(Box::new(chip), w)?.taught_over_link();
            w.set_controller(i, Controller::External(Box::new(c)))?;
            Ok(())
        };
        let mut p = SimPupil::recipe(s)
            .table(Some(start))
            .training(Some(training))
            .in_slot(Some(Box::new(put) as PutInSlot<'_, anyhow::Error>))
            .build()
            .unwrap();
        p.set_learning(false).unwrap();
        p.step(None).unwrap();
        p.step(None).unwrap();
        p.set_learning(true).unwrap();
        Lesson::new(p)
    }

    /// The rule: `robot teach` shows the figures that the page and the lab show, by
    /// the same rules. A robot (the robot program in `follow-training`) taught over the
    /// link by the scripted teacher until the criterion gives the very tally — criterion
    /// time, states met, every reward, the curves — of the same session in the simulator,
    /// and the same table.
    #[test]
    fn a_robot_taught_over_the_link_tallies_as_the_simulated_session() {
        let ft = Scenario::builtin("follow-training").unwrap();
        let mut client = emulated(&ft, 1);
        let mut pupil = LinkPupil::connect(&mut client).unwrap();
        pupil.set_learning(true).unwrap();
        let mut link = Lesson::new(pupil);
        let mut sim = simulated(&ft);
        assert_eq!(link.tally(), sim.tally(), "at the start");
        link.run(&mut Scripted, 900.0, true).unwrap();
        sim.run(&mut Scripted, 900.0, true).unwrap();
        let (l, s) = (link.tally(), sim.tally());
        println!(
            "over the link: criterion {:?} ms, met {}, rewards {} (sum {}), taught {} ms",
            l.criterion_ms,
            l.met_count(),
            l.rewards,
            l.reward_sum,
            l.taught_ms
        );
        assert!(s.criterion_ms.is_some(), "the simulated session reaches it");
        assert!(l.rewards > 100, "{l:?}");
        assert_eq!(l, s);
        assert_eq!(link.pupil().table(), sim.pupil().table());
        assert_eq!(link.pupil().unseen_steps(), 0);
    }

    /// A line too slow to see every step (the robot steps three times per question): the
    /// taught time still counts every step, two in three go unseen, and the criterion is
    /// still found from the tables read.
    #[test]
    fn unseen_steps_are_timed_and_counted() {
        let ft = Scenario::builtin("follow-training").unwrap();
        let mut client = emulated(&ft, 3);
        let mut pupil = LinkPupil::connect(&mut client).unwrap();
        pupil.set_learning(true).unwrap();
        let start = pupil.now_ms();
        let mut link = Lesson::new(pupil);
        for _ in 0..1000 {
            link.step(&mut Scripted).unwrap();
        }
        let t = link.tally();
        assert_eq!(t.taught_ms, 3000 * u64::from(STEP_MS));
        assert_eq!(t.last_ms - start, 3000 * u64::from(STEP_MS));
        assert_eq!(link.pupil().unseen_steps(), 2000);
        assert!(t.rewards > 0 && t.met_count() > 0, "{t:?}");
    }
}

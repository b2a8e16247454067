//! The yardstick of E1 and E2: the hand-written avoidance table beside the learned one, and
//! the punishments of avoidance learning by cause.

use teachbots_lab::avoidance::avoidance;
use teachbots_lab::yardstick;
use teachbots_sim::Scenario;

#[test]
fn the_yardstick_replays_the_learning_and_tests_both_tables_alike() {
    let open = Scenario::builtin("open").unwrap();
    for (robots, seed) in [(1, 11_u64), (4, 12)] {
        let (learned, _, y) = yardstick::measured(&open, robots, 90.0, 30.0, seed, 3).unwrap();
        // The observer rode along: the result is the experiment's own.
        let (alone, _) = avoidance(&open, robots, 90.0, 30.0, seed).unwrap();
        assert_eq!(
            learned.tables, alone.tables,
            "{robots} robot(s): the observer changed the run"
        );
        assert_eq!(learned.collisions_per_min, alone.collisions_per_min);
        // The brain's rewards replayed exactly.
        assert_eq!(y.replica_mismatches, 0);
        // The report's test is trial 1 of the same seed: the learned tables' figure is E1's/E2's.
        assert_eq!(y.learned_test_per_min, learned.collisions_per_min);
        assert_eq!(y.hand_test_per_min.len(), robots);
        assert_eq!(y.trials, 3);
        for p in &y.punishments {
            let punished = p.turn_in_open + p.front_static + p.front_robot + p.front_unseen;
            assert_eq!(p.rewards, p.positive + p.neutral + punished, "{p:?}");
            assert_eq!(
                p.total,
                i64::from(p.positive) - 2 * i64::from(punished),
                "{p:?}"
            );
            assert!(p.front_robot_after_forward <= p.front_robot, "{p:?}");
            assert!(p.explored_punished + p.tied_punished <= punished, "{p:?}");
        }
        // Per minute, the same totals.
        let per_min: i64 = y.reward_per_min.iter().flatten().sum();
        let total: i64 = y.punishments.iter().map(|p| p.total).sum();
        assert_eq!(per_min, total);
        let by_cause: u32 = y.punishments_per_min.iter().flatten().sum();
        let counted: u32 = y
            .punishments
            .iter()
            .map(|p| p.turn_in_open + p.front_static + p.front_robot)
            .sum();
        assert_eq!(by_cause, counted);
        // Alone, nothing is put down to another robot.
        if robots == 1 {
            assert_eq!(y.punishments[0].front_robot, 0);
        }
        println!("{robots} robot(s): {y:?}");
    }
}

use proptest::prelude::*;
use teachbots_brain::qtable::step_bonus;
use teachbots_brain::{Q_MAX, QTable, XorShift32};

proptest! {
    #![proptest_config(ProptestConfig::with_cases(100))]
    /// 100 cases × 10,000 random teacher updates = 10^6 updates of a 9×4 table: no value ever
    /// passes Q_MAX, nothing wraps, the update follows Algorithm 2 exactly, the untaught
    /// actions keep their order, and an update past Q_MAX leaves no other action at Q_MAX.
    #[test]
    fn excess_rule_keeps_order(seed: u32, init in prop::array::uniform4(0_u8..=239)) {
        let mut rng = XorShift32::new(seed);
        // A unique maximum per state to start with (the premise of "no ties at Q_MAX"):
        // action 3 holds 180..=239, the others at most 179.
        let row: [u8; 4] = core::array::from_fn(|a| init[a] / 4 + a as u8 * 60);
        let mut t = QTable::<9, 4>::from_rows([row; 9]);
        for _ in 0..10_000 {
            let s = rng.below(9) as usize;
            let a = rng.below(4) as usize;
            let next = rng.below(9) as usize;
            let r = [-1_i8, 1, 2][rng.below(3) as usize];
            let before = *t.row(s).unwrap();
            let f = step_bonus(t.max(next));
            let got = t.update_teacher(s, a, r, next).unwrap();
            let after = *t.row(s).unwrap();
            let v = i16::from(before[a]) + i16::from(r) + f;
            let excess = (v - i16::from(Q_MAX)).max(0);
            prop_assert_eq!(i16::from(got), v.clamp(0, i16::from(Q_MAX)));
            for b in 0..4 {
                prop_assert!(after[b] <= Q_MAX);
                if b != a {
                    let want = (i16::from(before[b]) - excess).max(0);
                    prop_assert_eq!(i16::from(after[b]), want, "excess {} off action {}", excess, b);
                    for c in 0..4 {
                        if c != a && before[b] >= before[c] {
                            prop_assert!(after[b] >= after[c], "order of {} and {} lost", b, c);
                        }
                    }
                }
            }
            if excess > 0 {
                // An update past Q_MAX leaves the taught action the only one at Q_MAX. (An
                // update that lands exactly on Q_MAX has no excess: Algorithm 2 tests `> 240`,
                // so such a landing can still tie with an action already there.)
                prop_assert!(after.iter().enumerate().all(|(b, &q)| b == a || q < Q_MAX));
            }
        }
    }

    /// The compact update and the plain cap stay in 0..=Q_MAX for any reward and gain.
    #[test]
    fn compact_and_plain_cap_stay_in_range(seed: u32, r: i8, m: u8) {
        let mut rng = XorShift32::new(seed);
        let mut t = QTable::<16, 3>::randomized(&mut rng, 9);
        for _ in 0..1000 {
            let (s, a, n) = (rng.below(16) as usize, rng.below(3) as usize, rng.below(16) as usize);
            let before = t.get(s, a).unwrap();
            let v = t.update_compact(s, a, r, m, n).unwrap();
            let want = (i32::from(before) + i32::from(r) * i32::from(m) + i32::from(step_bonus(t.max(n))))
                .clamp(0, i32::from(Q_MAX));
            // max(n) may have changed if n == s; recompute only when it did not.
            if n != s { prop_assert_eq!(i32::from(v), want); }
            prop_assert!(v <= Q_MAX);
            let p = t.update_plain_cap(s, a, r, n).unwrap();
            prop_assert!(p <= Q_MAX);
        }
    }
}

/// Long teaching with the plain cap piles up ties at Q_MAX; the excess rule does not.
#[test]
fn plain_cap_ties_excess_rule_does_not() {
    let mut excess = QTable::<1, 4>::zeroed();
    let mut plain = QTable::<1, 4>::zeroed();
    let mut rng = XorShift32::new(5);
    // A teacher who is right 80% of the time (action 2) in a state that pays +2.
    for _ in 0..20_000 {
        let a = if rng.below(10) < 8 {
            2
        } else {
            rng.below(4) as usize
        };
        excess.update_teacher(0, a, 2, 0).unwrap();
        plain.update_plain_cap(0, a, 2, 0).unwrap();
    }
    assert_eq!(excess.ties_at_max(0), 1, "excess rule: {:?}", excess.rows());
    assert_eq!(excess.greedy(0), 2);
    assert!(plain.ties_at_max(0) >= 2, "plain cap: {:?}", plain.rows());
}

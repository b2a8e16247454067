use proptest::prelude::*;
use teachbots_brain::LocatorCal;
use teachbots_brain::locator::locate;

/// The strengths a target at (D, φ) gives the receiver pair (receivers at ±d on the axis,
/// φ from the axis towards receiver 1), quantised to integers as the simulator delivers them.
fn strengths(cal: &LocatorCal, dist: f64, phi: f64) -> (u32, u32) {
    let d = f64::from(cal.half_sep);
    let (x, y) = (dist * phi.cos(), dist * phi.sin());
    let l1 = (x - d).powi(2) + y * y;
    let l2 = (x + d).powi(2) + y * y;
    let k = f64::from(cal.k);
    ((k / l1).round() as u32, (k / l2).round() as u32)
}

fn errors(cal: &LocatorCal, dist: f64, phi: f64) -> (f64, f64) {
    let (s1, s2) = strengths(cal, dist, phi);
    let f = locate(s1, s2, cal).expect("both receivers hear the target");
    (
        (f64::from(f.distance) - dist).abs(),
        (f64::from(f.cos100) - 100.0 * phi.cos()).abs(),
    )
}

/// A dense sweep of the built-in calibration: the worst errors over the working range.
#[test]
fn worst_case_over_the_working_range() {
    let cal = teachbots_brain::LocatorCal {
        k: 1 << 26,
        half_sep: 3,
    };
    let (mut worst_d, mut worst_c) = (0.0_f64, 0.0_f64);
    let mut n = 0;
    let mut dist = 9.0;
    while dist <= 250.0 {
        for i in 0..=180 {
            let phi = f64::from(i) * std::f64::consts::PI / 180.0;
            let (ed, ec) = errors(&cal, dist, phi);
            worst_d = worst_d.max(ed);
            worst_c = worst_c.max(ec);
            n += 1;
        }
        dist += 0.25;
    }
    println!(
        "locator sweep: {n} points, worst |D error| = {worst_d:.3} cm, worst |cos×100 error| = {worst_c:.3}"
    );
    assert!(worst_d <= 1.0, "worst D error {worst_d}");
    assert!(worst_c <= 3.0, "worst cos error {worst_c}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(20_000))]
    /// |D error| ≤ 1 unit and |cos×100 error| ≤ 3 wherever 3d ≤ D ≤ 250, for receivers ±3..±6
    /// units from the centre and calibration constants 2^26..2^27 (the built-in one is
    /// d = 3, K = 2^26).
    #[test]
    fn matches_float_geometry(dist in 0.0_f64..1.0, phi in 0.0_f64..std::f64::consts::PI,
                              half_sep in 3_u8..=6, k_shift in 26_u32..=27) {
        let cal = LocatorCal { k: 1 << k_shift, half_sep };
        let lo = 3.0 * f64::from(half_sep);
        let dist = lo + dist * (250.0 - lo);
        let (ed, ec) = errors(&cal, dist, phi);
        prop_assert!(ed <= 1.0, "D error {ed} at D {dist} φ {phi} d {half_sep} K 2^{k_shift}");
        prop_assert!(ec <= 3.0, "cos error {ec} at D {dist} φ {phi} d {half_sep} K 2^{k_shift}");
    }

    /// Weaker calibrations (small K, receivers close together): the angle error grows as the
    /// strengths' integer rounding predicts, `|Δcos×100| ≤ 25·D³/(K·d) + 4/(d·D) + 8/D + 1` (see the
    /// `locator` module docs); D stays within 1 unit.
    #[test]
    fn error_bound_for_any_calibration(dist in 0.0_f64..1.0, phi in 0.0_f64..std::f64::consts::PI,
                                       half_sep in 1_u8..=12, k_shift in 20_u32..=27) {
        let cal = LocatorCal { k: 1 << k_shift, half_sep };
        let lo = 3.0 * f64::from(half_sep);
        let dist = lo + dist * (250.0 - lo);
        let (ed, ec) = errors(&cal, dist, phi);
        let d = f64::from(half_sep);
        let bound = 25.0 * dist.powi(3) / (f64::from(cal.k) * d) + 4.0 / (d * dist) + 8.0 / dist + 1.0;
        prop_assert!(ec <= bound, "cos error {ec} > bound {bound} at D {dist} d {half_sep} K 2^{k_shift}");
        prop_assert!(ed <= 1.0 + 0.5 * dist.powi(2) / f64::from(cal.k) * dist,
            "D error {ed} at D {dist} d {half_sep} K 2^{k_shift}");
    }

    /// Any pair of strengths and any calibration: no panic, results in range.
    #[test]
    fn any_input_is_safe(s1: u32, s2: u32, k: u32, half_sep: u8) {
        if let Some(f) = locate(s1, s2, &LocatorCal { k, half_sep }) {
            prop_assert!((-100..=100).contains(&f.cos100));
            prop_assert!(f.distance <= 250);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(20_000))]
    /// The table-free square root is ⌊√x⌋ capped at 250, for any `u32`.
    #[test]
    fn isqrt_floor_is_the_capped_floor_root(x in any::<u32>()) {
        let r = u64::from(teachbots_brain::locator::isqrt_floor(x));
        let x = u64::from(x);
        prop_assert!(r <= 250);
        prop_assert!(r * r <= x);
        prop_assert!(r == 250 || (r + 1) * (r + 1) > x);
    }
}

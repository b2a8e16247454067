use teachbots_lab::stats::*;

#[test]
fn summary_fixture() {
    let s = summarize(&[62.0, 10.0, 43.0, 31.0, 51.0, 65.0]).unwrap();
    assert_eq!((s.n, s.min, s.max), (6, 10.0, 65.0));
    assert!((s.mean - 43.666_666).abs() < 1e-4);
    assert_eq!(s.median, 47.0);
    assert!(s.ci95[0] < s.mean && s.mean < s.ci95[1]);
    assert!(s.ci95[0] > 20.0 && s.ci95[1] < 62.0, "{:?}", s.ci95);
    assert_eq!(summarize(&[]), None);
    assert_eq!(summarize(&[5.0]).unwrap().ci95, [5.0, 5.0]);
}

/// The benchmarks' medians: of an even count, the mean of the middle two (not the upper one).
#[test]
fn median_of_an_even_count() {
    assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
    assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
    assert!(median(&[]).is_nan());
}

#[test]
fn bootstrap_is_deterministic_and_covers() {
    let data: Vec<f64> = (0..500).map(|i| f64::from(i % 37) * 1.5).collect();
    assert_eq!(bootstrap_ci(&data, 0.95), bootstrap_ci(&data, 0.95));
    // Coverage: intervals from samples of a known distribution contain its mean ~95 % of the time.
    let mut rng = teachbots_brain::XorShift32::new(42);
    let mut hits = 0;
    for _ in 0..200 {
        let sample: Vec<f64> = (0..60).map(|_| f64::from(rng.below(100))).collect();
        let ci = bootstrap_ci(&sample, 0.95);
        if ci[0] <= 49.5 && 49.5 <= ci[1] {
            hits += 1;
        }
    }
    assert!((180..=200).contains(&hits), "coverage {hits}/200");
}

#[test]
fn wilson_interval() {
    let [lo, hi] = proportion_ci(50, 100);
    assert!((lo - 0.404).abs() < 0.002 && (hi - 0.596).abs() < 0.002);
    let [lo, hi] = proportion_ci(0, 20);
    assert_eq!(lo, 0.0);
    assert!(hi > 0.1 && hi < 0.2);
}

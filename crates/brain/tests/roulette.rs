use teachbots_brain::{QTable, XorShift32};

/// Chi-square critical values at p = 0.001 for 1..=3 degrees of freedom.
const CHI2_999: [f64; 3] = [10.83, 13.82, 16.27];

fn chi_square<const A: usize>(row: [u8; A], draws: u32, seed: u32) -> f64 {
    let t = QTable::<1, A>::from_rows([row]);
    let mut rng = XorShift32::new(seed);
    let mut counts = [0_u32; A];
    for _ in 0..draws {
        counts[t.roulette(0, &mut rng)] += 1;
    }
    let total: f64 = row.iter().map(|&q| f64::from(q) + 1.0).sum();
    row.iter()
        .zip(counts)
        .map(|(&q, c)| {
            let expected = f64::from(draws) * (f64::from(q) + 1.0) / total;
            (f64::from(c) - expected).powi(2) / expected
        })
        .sum()
}

/// Frequencies match (Q+1)/Σ(Q+1) for skewed, flat, saturated and one-hot rows.
#[test]
fn frequencies_match_q_plus_one() {
    let rows4: [[u8; 4]; 5] = [
        [0, 0, 0, 0],
        [240, 240, 240, 240],
        [240, 0, 0, 0],
        [10, 50, 100, 200],
        [3, 7, 1, 239],
    ];
    for (i, row) in rows4.iter().enumerate() {
        let x2 = chi_square(*row, 400_000, 11 + i as u32);
        println!(
            "roulette {row:?}: chi-square {x2:.2} (df 3, critical {})",
            CHI2_999[2]
        );
        assert!(x2 < CHI2_999[2], "row {row:?}: chi-square {x2}");
    }
    for (i, row) in [[0_u8, 0, 0], [5, 120, 60], [240, 239, 0]]
        .iter()
        .enumerate()
    {
        let x2 = chi_square(*row, 300_000, 99 + i as u32);
        println!(
            "roulette {row:?}: chi-square {x2:.2} (df 2, critical {})",
            CHI2_999[1]
        );
        assert!(x2 < CHI2_999[1], "row {row:?}: chi-square {x2}");
    }
}

/// The test has power: a 3% bias on one action is detected.
#[test]
fn chi_square_detects_a_biased_wheel() {
    let row = [100_u8, 100, 100, 100];
    let mut rng = XorShift32::new(3);
    let t = QTable::<1, 4>::from_rows([row]);
    let draws = 400_000_u32;
    let mut counts = [0_u32; 4];
    for _ in 0..draws {
        let mut a = t.roulette(0, &mut rng);
        if a == 1 && rng.below(100) < 3 {
            a = 0; // a biased wheel
        }
        counts[a] += 1;
    }
    let expected = f64::from(draws) / 4.0;
    let x2: f64 = counts
        .iter()
        .map(|&c| (f64::from(c) - expected).powi(2) / expected)
        .sum();
    assert!(x2 > CHI2_999[2], "bias not detected: {x2}");
}

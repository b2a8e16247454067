//! Summary statistics with 95 % confidence intervals.
//!
//! Capture times are skewed (a long tail of slow trials), so the 95 % interval of the mean is
//! the **percentile bootstrap** (2,000 resamples) rather than a normal approximation. The
//! resampling RNG is seeded from the data's length (stream `Bootstrap` of the one seed scheme,
//! [`teachbots_sim::rng`]), so the same data give the same interval, bit for bit.

use serde::{Deserialize, Serialize};
use teachbots_brain::XorShift32;
use teachbots_sim::rng::{Stream, seed32_for};

/// Number of bootstrap resamples.
pub const RESAMPLES: usize = 2000;

/// Summary of a sample.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Sample size.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Median (mean of the two middle values for an even size).
    pub median: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// 95 % confidence interval of the mean, `[low, high]`.
    pub ci95: [f64; 2],
}

/// The median of sorted data (NaN for none).
fn median_sorted(s: &[f64]) -> f64 {
    match s.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => s[n / 2],
        n => (s[n / 2 - 1] + s[n / 2]) / 2.0,
    }
}

/// The median of `data` in any order (the mean of the two middle values for an even count;
/// NaN for none).
pub fn median(data: &[f64]) -> f64 {
    let mut s = data.to_vec();
    s.sort_by(f64::total_cmp);
    median_sorted(&s)
}

/// Summarise `data`; None when it is empty.
pub fn summarize(data: &[f64]) -> Option<Summary> {
    if data.is_empty() {
        return None;
    }
    let mut s = data.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    let mean = s.iter().sum::<f64>() / n as f64;
    Some(Summary {
        n,
        mean,
        median: median_sorted(&s),
        min: s[0],
        max: s[n - 1],
        ci95: bootstrap_ci(&s, 0.95),
    })
}

/// Percentile-bootstrap interval of the mean at `level`.
pub fn bootstrap_ci(data: &[f64], level: f64) -> [f64; 2] {
    let n = data.len();
    if n < 2 {
        let v = data.first().copied().unwrap_or(f64::NAN);
        return [v, v];
    }
    let mut rng = XorShift32::new(seed32_for(n as u64, Stream::Bootstrap, 0));
    let mut means: Vec<f64> = (0..RESAMPLES)
        .map(|_| {
            let mut sum = 0.0;
            for _ in 0..n {
                let i = ((u64::from(rng.next_u32()) * n as u64) >> 32) as usize;
                sum += data[i];
            }
            sum / n as f64
        })
        .collect();
    means.sort_by(f64::total_cmp);
    let tail = (1.0 - level) / 2.0;
    let lo = ((RESAMPLES as f64) * tail).floor() as usize;
    let hi = ((RESAMPLES as f64) * (1.0 - tail)).ceil() as usize - 1;
    [means[lo], means[hi.min(RESAMPLES - 1)]]
}

/// Wilson 95 % interval of a proportion `k / n`.
pub fn proportion_ci(k: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [f64::NAN, f64::NAN];
    }
    let z = 1.959_964_f64;
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let den = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / den;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / den;
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

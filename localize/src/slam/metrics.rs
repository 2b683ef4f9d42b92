//! The paper's metrics: error rate (share of poses whose |error| exceeds 0.5 m) and error
//! statistics of one trajectory.

use serde::{Deserialize, Serialize};

/// The error threshold of the error rate, m (the industry precision the paper cites).
pub const ERROR_THRESHOLD_M: f64 = 0.5;

/// Error statistics of one estimated trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Share of poses with |x̂ − x| > 0.5 m.
    pub error_rate: f64,
    /// Median |x̂ − x|, m.
    pub median_error_m: f64,
    /// Mean |x̂ − x|, m.
    pub mean_error_m: f64,
    /// Largest |x̂ − x|, m.
    pub max_error_m: f64,
}

/// Median of a list (mean of the middle two for an even count); 0 for an empty list.
pub fn median(values: &[f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

/// Metrics of `estimate` against `truth` (same length).
pub fn metrics(estimate: &[f64], truth: &[f64]) -> Metrics {
    let e: Vec<f64> = estimate.iter().zip(truth).map(|(a, b)| (a - b).abs()).collect();
    let n = e.len().max(1) as f64;
    Metrics {
        error_rate: e.iter().filter(|&&v| v > ERROR_THRESHOLD_M).count() as f64 / n,
        median_error_m: median(&e),
        mean_error_m: e.iter().sum::<f64>() / n,
        max_error_m: e.iter().copied().fold(0.0, f64::max),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_by_hand() {
        let m = metrics(&[0.0, 1.0, 2.6, 3.0], &[0.0, 1.2, 2.0, 4.0]);
        assert_eq!(m.error_rate, 0.5);
        assert!((m.median_error_m - 0.4).abs() < 1e-12);
        assert!((m.mean_error_m - 0.45).abs() < 1e-12);
        assert!((m.max_error_m - 1.0).abs() < 1e-12);
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
    }
}

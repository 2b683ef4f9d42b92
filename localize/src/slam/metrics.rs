//! The paper's metrics: error rate (share of poses whose |error| exceeds 0.5 m) and error
//! statistics of one trajectory.

use crate::dataset::truth::Truth;
use serde::{Deserialize, Serialize};

/// The error threshold of the error rate, m (the industry precision the paper cites).
pub const ERROR_THRESHOLD_M: f64 = 0.5;

/// A survey whose error rate exceeds this has failed: the benchmark diagnoses it, and a
/// lineage off its reference at no more than this share of the poses has followed it
/// (`echo_slam::check_against`).
pub const FAILED_SURVEY_ERROR_RATE: f64 = 0.05;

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

/// Share of poses whose error is within `k` times the reported σ: about 0.68 at k = 1 and 0.95
/// at k = 2 for an honest Gaussian σ. A pose reported with σ = 0 counts as within only when its
/// error is 0 too.
pub fn within_sigmas(estimate: &[f64], sigma: &[f64], truth: &[f64], k: f64) -> f64 {
    let n = estimate.len().min(sigma.len()).min(truth.len());
    if n == 0 {
        return 0.0;
    }
    (0..n).filter(|&t| (estimate[t] - truth[t]).abs() <= k * sigma[t]).count() as f64 / n as f64
}

/// The probability that a pose lies more than [`ERROR_THRESHOLD_M`] from its estimate, the
/// share of such poses being the error rate: the chance each pose counts against it. The pose's
/// position is taken as a mixture of Gaussians, `components` (π_k, d_k) with weights π_k
/// (summing to 1) centred d_k from the estimate, each with standard deviation `sigma`:
/// P = Σ_k π_k·[Φ((−h − d_k)/σ) + Φ((d_k − h)/σ)], h the threshold, Φ the standard normal
/// distribution function. One component at 0 is a Gaussian σ: P = erfc(h/(σ√2)), 0.05 at
/// σ = h/1.96. With σ = 0 a component counts wholly when |d_k| > h.
pub fn off_probability(components: &[(f64, f64)], sigma: f64) -> f64 {
    outside(components, sigma, ERROR_THRESHOLD_M)
}

/// The mixture's mass farther than `h` from the estimate (see [`off_probability`]).
fn outside(components: &[(f64, f64)], sigma: f64, h: f64) -> f64 {
    let phi = |z: f64| 0.5 * libm::erfc(-z / std::f64::consts::SQRT_2);
    let p: f64 = components
        .iter()
        .map(|&(w, d)| {
            if sigma > 0.0 {
                w * (phi((-h - d) / sigma) + phi((d - h) / sigma))
            } else if d.abs() > h {
                w
            } else {
                0.0
            }
        })
        .sum();
    p.clamp(0.0, 1.0)
}

/// The σ to report for a pose whose position is the mixture of [`off_probability`]: half the
/// half-width of the interval around the estimate that holds 95.45 % of the mixture, the
/// share a Gaussian holds within 2σ. One component at 0 gives `sigma` itself.
///
/// Why not the mixture's standard deviation: a competitor of small weight far away (a lateral
/// length off) dominates it, so that an estimate right to a few centimetres reports a σ of
/// half a metre and nearly every error falls within 1σ. The interval reads the mixture as the user
/// reads σ, x̂ ± 2σ; the mass outside it is the same 4.55 % as a Gaussian's, wherever it lies.
pub fn mixture_sigma(components: &[(f64, f64)], sigma: f64) -> f64 {
    const OUTSIDE_2_SIGMA: f64 = 0.045_500_263_896_358_4;
    if components.iter().all(|&(w, d)| w <= 0.0 || d == 0.0) {
        return sigma;
    }
    let (mut lo, mut hi) = (0.0, components.iter().map(|c| c.1.abs()).fold(0.0, f64::max) + 4.0 * sigma);
    // Bisection on the half-width: the mass outside falls monotonically as it widens.
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if outside(components, sigma, mid) > OUTSIDE_2_SIGMA {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * hi
}

/// How far a mapped feature may lie from a true one and still match it, in x and in l, m.
pub const MAP_MATCH_M: f64 = 0.5;

/// A map scored against the true one.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MapScore {
    /// True features (manholes, ends, blockages at (x, 0); laterals at (x, l)).
    pub true_features: usize,
    /// True features matched by a mapped one.
    pub recalled: usize,
    /// Mapped features that match nothing true.
    pub phantoms: usize,
}

impl MapScore {
    /// Recalled / true features (1 for an empty true map).
    pub fn recall(&self) -> f64 {
        if self.true_features == 0 { 1.0 } else { self.recalled as f64 / self.true_features as f64 }
    }
}

/// The true map a mapped one is scored against: its features, and the route's minor
/// reflectors (joints, bends), which echo weakly, so that a map may show them but need not.
#[derive(Debug, Clone, Copy)]
pub struct TrueMap<'a> {
    /// Feature positions, m.
    pub positions_m: &'a [f64],
    /// Their lateral lengths (0 for a reflector), m.
    pub lateral_lengths_m: &'a [f64],
    /// Minor reflectors' positions, m.
    pub minor_m: &'a [f64],
}

impl<'a> TrueMap<'a> {
    /// The map of a truth file.
    pub fn of(truth: &'a Truth) -> Self {
        Self { positions_m: &truth.map.positions_m, lateral_lengths_m: &truth.map.lateral_lengths_m, minor_m: &truth.minor_reflectors_m }
    }

    fn features(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.positions_m.iter().copied().zip(self.lateral_lengths_m.iter().copied())
    }

    /// Whether mapped feature `f` = (x, l) is a true one by [`map_score`]'s rule: it matches a
    /// feature, a lateral's junction or a minor reflector (else it is a phantom).
    pub fn explains(&self, f: (f64, f64)) -> bool {
        self.features().any(|(m, l)| near(f, m, l) || (l > 0.0 && near(f, m, 0.0))) || self.minor_m.iter().any(|&m| near(f, m, 0.0))
    }
}

/// Scores mapped features `(x, l)` against the true map.
///
/// The matching rule: a true feature at (m, l) is recalled when a mapped feature lies within
/// [`MAP_MATCH_M`] of it in both x and l — a manhole, route end or blockage at (m, 0), a
/// lateral at (m, l). A lateral's junction also reflects at (m, 0), and a joint or a bend at
/// its position: a mapped reflector there is neither a recall nor a phantom. Every other mapped
/// feature is a phantom. One mapped feature may match more than one true feature when they lie
/// closer than the tolerance.
pub fn map_score(mapped: &[(f64, f64)], truth: &TrueMap) -> MapScore {
    let recalled = truth.features().filter(|&(m, l)| mapped.iter().any(|&f| near(f, m, l))).count();
    let phantoms = mapped.iter().filter(|&&f| !truth.explains(f)).count();
    MapScore { true_features: truth.positions_m.len(), recalled, phantoms }
}

/// Whether mapped feature `(x, l)` matches a true one at `(m, lm)` ([`map_score`]'s rule).
fn near((x, l): (f64, f64), m: f64, lm: f64) -> bool {
    (x - m).abs() <= MAP_MATCH_M && (l - lm).abs() <= MAP_MATCH_M
}

/// Laterals at least this long count for the lateral recall, m.
pub const LATERAL_RECALL_MIN_M: f64 = 1.0;

/// The share of the true laterals at least [`LATERAL_RECALL_MIN_M`] long whose far end the front
/// end heard (`heard`, per true feature: `scoring::far_ends_heard`) that a mapped feature
/// matches by [`map_score`]'s rule; None when there is no such lateral. What a map can be asked
/// to recall: a lateral whose far end no detection shows leaves only its junction's echo.
pub fn lateral_recall(mapped: &[(f64, f64)], truth: &TrueMap, heard: &[bool]) -> Option<f64> {
    let due: Vec<(f64, f64)> = truth.features().zip(heard).filter(|&((_, l), &h)| h && l >= LATERAL_RECALL_MIN_M).map(|(f, _)| f).collect();
    if due.is_empty() {
        return None;
    }
    let recalled = due.iter().filter(|&&(m, l)| mapped.iter().any(|&f| near(f, m, l))).count();
    Some(recalled as f64 / due.len() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// P(|X| > h) for X a mixture, by a Riemann sum of its density on a 0.1 mm grid over ±30 m.
    fn off_by_quadrature(components: &[(f64, f64)], sigma: f64) -> f64 {
        off_by_quadrature_at(components, sigma, ERROR_THRESHOLD_M)
    }

    /// The mixture's mass farther than `h` from 0, by the rectangle rule.
    fn off_by_quadrature_at(components: &[(f64, f64)], sigma: f64, h: f64) -> f64 {
        let density = |x: f64| -> f64 {
            components
                .iter()
                .map(|&(w, d)| w * (-0.5 * ((x - d) / sigma).powi(2)).exp() / (sigma * (2.0 * std::f64::consts::PI).sqrt()))
                .sum()
        };
        let (lo, hi) = (-30.0, 30.0);
        let n = 600_000;
        let dx = (hi - lo) / n as f64;
        (0..=n).map(|i| lo + i as f64 * dx).filter(|x| x.abs() > h).map(|x| density(x) * dx).sum()
    }

    #[test]
    fn the_off_probability_of_a_gaussian_is_its_two_tails_beyond_the_threshold() {
        // σ = h/1.96: the 95 % interval ends at the threshold.
        assert!((off_probability(&[(1.0, 0.0)], ERROR_THRESHOLD_M / 1.959_964) - 0.05).abs() < 1e-6);
        // One σ: 2·(1 − Φ(1)) = 0.3173.
        assert!((off_probability(&[(1.0, 0.0)], ERROR_THRESHOLD_M) - 0.317_310_5).abs() < 1e-6);
        assert_eq!(off_probability(&[(1.0, 0.0)], 0.0), 0.0);
        assert_eq!(off_probability(&[(0.7, 0.0), (0.3, 2.0)], 0.0), 0.3);
    }

    #[test]
    fn the_off_probability_of_a_mixture_equals_its_density_integrated_beyond_the_threshold() {
        for (components, sigma) in
            [(vec![(0.8, 0.0), (0.2, 2.2)], 0.3), (vec![(0.5, 0.0), (0.3, -0.6), (0.2, 0.45)], 0.12), (vec![(0.9, 0.0), (0.1, 1.1)], 0.8)]
        {
            let p = off_probability(&components, sigma);
            let q = off_by_quadrature(&components, sigma);
            assert!((p - q).abs() < 1e-4, "{components:?} σ {sigma}: {p} against {q}");
        }
    }

    #[test]
    fn a_mixture_sigma_reads_the_mixture_s_95_percent_interval() {
        // One Gaussian: its own σ.
        assert!((mixture_sigma(&[(1.0, 0.0)], 0.07) - 0.07).abs() < 1e-9);
        // Its 2σ interval holds 95.45 % of the mixture, by quadrature.
        let mix = [(0.7, 0.0), (0.2, 1.3), (0.1, -2.0)];
        let s = mixture_sigma(&mix, 0.1);
        let inside = 1.0 - off_by_quadrature_at(&mix, 0.1, 2.0 * s);
        assert!((inside - 0.9545).abs() < 1e-3, "{inside}");
        // A far competitor lighter than 4.55 % widens it by a fifth (its 3 % leave 1.55 % to
        // the main component's tails, beyond 2.42σ), where the mixture's standard deviation
        // doubles (√(1 + 0.03·10²) σ); a heavier one takes the interval out to it.
        let light = mixture_sigma(&[(0.97, 0.0), (0.03, 1.0)], 0.1);
        assert!((light - 0.1 * 2.42 / 2.0).abs() < 0.002, "{light}");
        assert!(mixture_sigma(&[(0.8, 0.0), (0.2, 1.0)], 0.1) > 0.5);
        // σ = 0: the interval reaches the farthest component it needs.
        assert!((mixture_sigma(&[(0.5, 0.0), (0.5, 0.8)], 0.0) - 0.4).abs() < 1e-9);
    }

    #[test]
    fn calibration_and_map_score_by_hand() {
        let (x, s, t) = ([0.0, 1.0, 2.0, 3.0], [0.1, 0.1, 1.0, 0.0], [0.05, 1.15, 4.5, 3.0]);
        assert_eq!(within_sigmas(&x, &s, &t, 1.0), 0.5);
        assert_eq!(within_sigmas(&x, &s, &t, 2.0), 0.75);
        // Truth: manholes at 0 and 30, a 2.2 m lateral at 21.6, a bend at 12.
        let (m, l, minor) = ([0.0, 21.6, 30.0], [0.0, 2.2, 0.0], [12.0]);
        let truth = TrueMap { positions_m: &m, lateral_lengths_m: &l, minor_m: &minor };
        // The lateral's junction at (21.6, 0) and the bend at (12.3, 0) are allowed; (10, 0),
        // and a lateral at the bend, are phantoms; the far manhole is missed.
        let score = map_score(&[(0.2, 0.0), (21.5, 2.4), (21.7, 0.1), (10.0, 0.0), (12.3, 0.0), (12.0, 3.0)], &truth);
        assert_eq!(score, MapScore { true_features: 3, recalled: 2, phantoms: 2 });
        assert!((score.recall() - 2.0 / 3.0).abs() < 1e-12);
        // Without the bend on the list, a reflector there is a phantom too.
        let bare = TrueMap { minor_m: &[], ..truth };
        assert_eq!(map_score(&[(12.3, 0.0)], &bare).phantoms, 1);
        assert_eq!(map_score(&[(12.3, 0.0)], &truth).phantoms, 0);
        // Laterals of 2.2 m (heard, recalled), 3 m at 10 (heard, missed) and 0.8 m at 15 (too
        // short to count), and one of 2 m at 25 whose far end was never heard.
        let (m, l) = ([0.0, 10.0, 15.0, 21.6, 25.0], [0.0, 3.0, 0.8, 2.2, 2.0]);
        let heard = [false, true, true, true, false];
        let truth = TrueMap { positions_m: &m, lateral_lengths_m: &l, minor_m: &[] };
        assert_eq!(lateral_recall(&[(21.5, 2.4), (15.0, 0.8), (25.0, 2.0)], &truth, &heard), Some(0.5));
        assert_eq!(lateral_recall(&[], &truth, &[false; 5]), None);
    }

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

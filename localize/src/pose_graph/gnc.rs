//! Graduated non-convexity with a truncated least-squares loss (Yang, Antonante, Tzoumas and
//! Carlone, "Graduated Non-Convexity for Robust Spatial Perception", RA-L 2020; the paper's
//! ref. \[43\]).
//!
//! Each robust edge k has a weight w_k. The TLS loss caps an edge's cost at c̄² (normalised
//! residual c̄, default 3: a 3σ gate). GNC starts from a convex surrogate (μ small) and makes it
//! non-convex step by step (μ ← 1.4μ), alternating a weighted solve with the closed-form
//! weight update
//! w = 0 if r² ≥ (μ+1)/μ·c̄², w = 1 if r² ≤ μ/(μ+1)·c̄², else w = c̄·√(μ(μ+1))/|r| − μ,
//! until the weights are binary. Trusted edges (odometry) and priors keep weight 1.

use super::{PoseGraph, Solution};

/// GNC settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct GncSettings {
    /// TLS threshold on the normalised residual (default 3).
    pub threshold: f64,
    /// Growth of μ per iteration (default 1.4, as in Yang et al.).
    pub mu_step: f64,
    /// Most iterations (default 100).
    pub max_iterations: usize,
}

impl Default for GncSettings {
    fn default() -> Self {
        Self { threshold: 3.0, mu_step: 1.4, max_iterations: 100 }
    }
}

/// The robust solution and the final weights (0 marks a rejected edge).
#[derive(Debug, Clone, PartialEq)]
pub struct RobustSolution {
    /// The solution with the final weights.
    pub solution: Solution,
    /// Weight of each robust edge.
    pub weights: Vec<f64>,
}

/// Runs GNC-TLS on `graph`; None if the graph is singular. Marginal σ are computed only when
/// `with_sigma` (they cost one solve per pose).
pub fn solve_robust(graph: &PoseGraph, s: GncSettings, with_sigma: bool) -> Option<RobustSolution> {
    let m = graph.robust.len();
    let mut w = vec![1.0; m];
    let mut sol = graph.solve(&w, false)?;
    let c2 = s.threshold * s.threshold;
    let r2max = (0..m).map(|k| graph.residual(k, &sol.x).powi(2)).fold(0.0, f64::max);
    if 2.0 * r2max > c2 {
        let mut mu = c2 / (2.0 * r2max - c2);
        for _ in 0..s.max_iterations {
            for (k, wk) in w.iter_mut().enumerate() {
                let r2 = graph.residual(k, &sol.x).powi(2);
                *wk = if r2 >= (mu + 1.0) / mu * c2 {
                    0.0
                } else if r2 <= mu / (mu + 1.0) * c2 {
                    1.0
                } else {
                    (s.threshold * (mu * (mu + 1.0)).sqrt() / r2.sqrt() - mu).clamp(0.0, 1.0)
                };
            }
            sol = graph.solve(&w, false)?;
            if w.iter().all(|&v| v == 0.0 || v == 1.0) && mu > 1.0 {
                break;
            }
            mu *= s.mu_step;
        }
        // Final binary decision at the TLS threshold.
        for (k, wk) in w.iter_mut().enumerate() {
            *wk = if graph.residual(k, &sol.x).powi(2) <= c2 { 1.0 } else { 0.0 };
        }
    }
    let solution = graph.solve(&w, with_sigma)?;
    Some(RobustSolution { solution, weights: w })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pose_graph::{Edge, Prior};

    #[test]
    fn injected_outlier_constraints_are_rejected() {
        // True positions 0, 2, 4, …; noisy odometry; exact relative edges, a third of them outliers.
        let n = 20;
        let truth: Vec<f64> = (0..n).map(|t| 2.0 * t as f64).collect();
        let mut g = PoseGraph { n, ..Default::default() };
        for t in 1..n {
            let noise = if t % 2 == 0 { 0.4 } else { -0.3 };
            g.fixed.push(Edge { i: t - 1, j: t, value: 2.0 + noise, sigma: 0.5 });
        }
        g.priors.push(Prior { t: 0, value: 0.0, sigma: 1e-3 });
        let mut outliers = Vec::new();
        for i in 0..n {
            for j in i + 1..(i + 4).min(n) {
                let k = g.robust.len();
                let bad = k % 3 == 1;
                let value = truth[j] - truth[i] + if bad { 5.0 + k as f64 * 0.1 } else { 0.0 };
                if bad {
                    outliers.push(k);
                }
                g.robust.push(Edge { i, j, value, sigma: 0.05 });
            }
        }
        let r = solve_robust(&g, GncSettings::default(), false).unwrap();
        for (k, &w) in r.weights.iter().enumerate() {
            assert_eq!(w == 0.0, outliers.contains(&k), "edge {k} weight {w}");
        }
        for (x, t) in r.solution.x.iter().zip(&truth) {
            assert!((x - t).abs() < 0.05, "{x} vs {t}");
        }
        // Plain least squares with the outliers is far off.
        let plain = g.solve(&vec![1.0; g.robust.len()], false).unwrap();
        assert!(plain.x.iter().zip(&truth).any(|(x, t)| (x - t).abs() > 0.5));
    }
}

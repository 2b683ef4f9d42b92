//! Baselines: odometry with the known ends, and idealised loop closures.

use super::Input;
use crate::pose_graph::Edge;
use crate::{LocalizeError, Result};

/// Odometry with both ends known, in closed form: the closure error e = x_end − (x₀ + Σu) is
/// spread along the chain in proportion to each step's variance (equal steps: evenly), which
/// is the least-squares solution; σ_t² = σu²·t(T − t)/T (a Brownian bridge). Without a known
/// end this is dead reckoning, σ_t = σu√t.
pub fn odometry_with_ends(input: &Input) -> (Vec<f64>, Vec<f64>) {
    let n = input.echoes.len();
    let dr = input.dead_reckoning();
    let steps = (n - 1).max(1) as f64;
    match input.end_m {
        Some(end) if n > 1 => {
            let e = end - dr[n - 1];
            let x = dr.iter().enumerate().map(|(t, v)| v + e * t as f64 / steps).collect();
            let s = (0..n).map(|t| input.sigma_u_m * (t as f64 * (steps - t as f64) / steps).max(0.0).sqrt()).collect();
            (x, s)
        }
        _ => (dr, (0..n).map(|t| input.sigma_u_m * (t as f64).sqrt()).collect()),
    }
}

/// What the loop-closure emulation may know: true positions and feature positions.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopClosureTruth {
    /// True positions of the poses, m.
    pub positions_m: Vec<f64>,
    /// Positions of the map's features, m.
    pub features_m: Vec<f64>,
    /// Recognition range, m (default 1.5: what a camera in a dark pipe recognises).
    pub range_m: f64,
}

/// Default recognition range of the loop-closure emulation, m.
pub const DEFAULT_RECOGNITION_RANGE_M: f64 = 1.5;

/// Perfect short-range recognition: every pair of poses within `range_m` of the same feature
/// gets an exact relative constraint (their true difference), solved with odometry and the end
/// priors.
pub fn loop_closure(input: &Input, truth: &LoopClosureTruth) -> Result<(Vec<f64>, Vec<f64>)> {
    let n = input.echoes.len();
    if truth.positions_m.len() != n {
        return Err(LocalizeError::Input(format!("truth has {} poses, the input {}", truth.positions_m.len(), n)));
    }
    let mut g = input.base_graph();
    for &m in &truth.features_m {
        let near: Vec<usize> = (0..n).filter(|&t| (truth.positions_m[t] - m).abs() <= truth.range_m).collect();
        for (a, &i) in near.iter().enumerate() {
            for &j in &near[a + 1..] {
                g.fixed.push(Edge { i, j, value: truth.positions_m[j] - truth.positions_m[i], sigma: 1e-3 });
            }
        }
    }
    let s = g.solve(&[], true).ok_or_else(|| LocalizeError::Input("the loop-closure pose graph is singular".into()))?;
    Ok((s.x, s.sigma))
}

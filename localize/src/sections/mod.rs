//! *estimate-measurements-location* (Algorithm 2): grouping poses into pipe sections.
//!
//! Poses between the same two laterals share their static (second-order) echoes, so their
//! echo densities are alike. Per pose a Gaussian-mixture density ([`density`](mod@density)); a symmetric KL
//! divergence matrix ([`divergence`]); a threshold ε_d from 2-means ([`threshold`]); the
//! same-section probability
//!
//! p(t₁, t₂) = 1/(1 + exp((D − ε_d)/s)) · exp(−d²/(2·ū²·|t₂ − t₁|)),
//!
//! where the first factor is the paper's "−S(D, μ = ε_d)" read as a decreasing logistic (high
//! for a small divergence) with scale s the lower cluster's standard deviation (the paper's
//! σ² = Σz is in metres, not in divergence units), and the second is the journal version's
//! odometry term: d = |Σu| between the poses and ū the mean step, a random-walk prior that makes
//! poses far apart unlikely to share a section. (Read literally with Σu the odometry variance,
//! that term would vanish for any movement; the mean step is the sound scale.)
//!
//! Sections: the robot passes several laterals, so one Fiedler vector (one cut) is not enough.
//! We bisect recursively: split a range at the largest jump of its Fiedler vector, keep the
//! split when its normalised cut is below `max_ncut` (the cut is significant) and both parts
//! have at least `min_len` poses, and recurse into both parts. Recursive bisection keeps every
//! section contiguous in time, as a one-way traverse requires; several eigenvectors at once
//! would need a clustering step that may not. Ranges longer than `max_dense` poses are first
//! split at their weakest time cut (smallest normalised cut), so the dense eigen-decomposition
//! stays small and the cost linear in the number of poses.
//!
//! How well it works: on `long_pipe.toml` at the Fig. 8 defaults (σu = 0.5 m), over 20
//! trajectories, 84 boundaries were proposed of which 63 fall exactly on one of the 100 true
//! lateral passings (band 4, max_ncut 0.6; a wider band or a stricter cut finds fewer). Static
//! echoes mostly survive a lateral (most feature pairs stay on either side of the robot), so
//! the divergence between sections is only moderately larger than within one; the later steps
//! are built not to depend on exact sections (see `slam::classification` and
//! `slam::relations::View`).

pub mod density;
pub mod divergence;
pub mod spectral;
pub mod threshold;

use density::{Grid, density};
use divergence::banded_divergences;
use nalgebra::DMatrix;
use spectral::{fiedler_split, normalised_cut};
use std::ops::Range;

/// Settings of the section estimate.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SectionSettings {
    /// Uniform share mixed into each density (default 1e-3).
    pub floor: f64,
    /// Pairs at most this many poses apart are compared (default 16: a few sections).
    pub band: usize,
    /// A split is kept when its normalised cut is below this (default 0.4).
    pub max_ncut: f64,
    /// Fewest poses in a section (default 2).
    pub min_len: usize,
    /// Largest range given to the dense eigen-decomposition (default 150).
    pub max_dense: usize,
    /// Most grid points of a density (default 4000).
    pub max_grid: usize,
}

impl Default for SectionSettings {
    fn default() -> Self {
        Self { floor: 1e-3, band: 16, max_ncut: 0.4, min_len: 2, max_dense: 150, max_grid: 4000 }
    }
}

/// The same-section probabilities of pose pairs within the band: `p[t][k − 1]` for (t, t + k).
#[derive(Debug, Clone, PartialEq)]
pub struct SectionGraph {
    /// Banded probabilities.
    pub p: Vec<Vec<f64>>,
}

impl SectionGraph {
    fn weight(&self, i: usize, j: usize) -> f64 {
        let (a, b) = (i.min(j), i.max(j));
        if a == b { 0.0 } else { self.p[a].get(b - a - 1).copied().unwrap_or(0.0) }
    }

    /// The boundary b (relative to `r.start`, at least `margin` poses from either end) whose
    /// split of `r` has the smallest normalised cut, in O(n·band²) from the banded weights.
    fn weakest_time_cut(&self, r: Range<usize>, margin: usize) -> usize {
        let band = self.p.iter().map(Vec::len).max().unwrap_or(0);
        let deg: Vec<f64> =
            r.clone().map(|i| (i.saturating_sub(band).max(r.start)..(i + band + 1).min(r.end)).map(|j| self.weight(i, j)).sum()).collect();
        let mut prefix = vec![0.0];
        for d in &deg {
            prefix.push(prefix[prefix.len() - 1] + d);
        }
        let total = prefix[prefix.len() - 1];
        let ncut = |b: usize| {
            let at = r.start + b;
            let cut: f64 = (at.saturating_sub(band).max(r.start)..at)
                .map(|i| (at..(i + band + 1).min(r.end)).map(|j| self.weight(i, j)).sum::<f64>())
                .sum();
            let (a, bb) = (prefix[b], total - prefix[b]);
            if a <= 0.0 || bb <= 0.0 { 2.0 } else { cut / a + cut / bb }
        };
        (margin..r.len() - margin).min_by(|&a, &b| ncut(a).total_cmp(&ncut(b))).unwrap_or(r.len() / 2)
    }

    fn dense(&self, r: Range<usize>) -> DMatrix<f64> {
        let n = r.len();
        DMatrix::from_fn(n, n, |i, j| self.weight(r.start + i, r.start + j))
    }
}

/// Builds the section graph of echo sets `echoes` with odometry `odometry` (one fewer).
pub fn section_graph(echoes: &[Vec<f64>], odometry: &[f64], sigma_z_m: f64, range_m: f64, s: &SectionSettings) -> SectionGraph {
    let grid = Grid::new(range_m, sigma_z_m, s.max_grid);
    use rayon::prelude::*;
    let dens: Vec<Vec<f64>> = echoes.par_iter().map(|z| density(z, sigma_z_m, grid, s.floor)).collect();
    let div = banded_divergences(&dens, s.band);
    let values: Vec<f64> = div.iter().flatten().copied().collect();
    let Some(th) = threshold::threshold(&values) else {
        return SectionGraph { p: div.iter().map(|r| vec![0.0; r.len()]).collect() };
    };
    let mean_step =
        if odometry.is_empty() { 1.0 } else { (odometry.iter().map(|u| u.abs()).sum::<f64>() / odometry.len() as f64).max(1e-6) };
    let mut cum = vec![0.0];
    for u in odometry {
        cum.push(cum[cum.len() - 1] + u);
    }
    let p = div
        .iter()
        .enumerate()
        .map(|(t, row)| {
            row.iter()
                .enumerate()
                .map(|(k, &d)| {
                    let steps = (k + 1) as f64;
                    let travelled = cum[t + k + 1] - cum[t];
                    let sig = 1.0 / (1.0 + ((d - th.epsilon) / th.scale).exp());
                    sig * (-travelled * travelled / (2.0 * mean_step * mean_step * steps)).exp()
                })
                .collect()
        })
        .collect();
    SectionGraph { p }
}

/// Contiguous sections of poses 0..n (Algorithm 2's τ).
pub fn partition(graph: &SectionGraph, s: &SectionSettings) -> Vec<Range<usize>> {
    let n = graph.p.len();
    let mut out = Vec::new();
    let mut stack = vec![0..n];
    while let Some(r) = stack.pop() {
        if r.len() > s.max_dense {
            let b = graph.weakest_time_cut(r.clone(), s.max_dense / 4);
            stack.push(r.start + b..r.end);
            stack.push(r.start..r.start + b);
            continue;
        }
        let w = graph.dense(r.clone());
        match fiedler_split(&w, s.min_len) {
            Some(b) if normalised_cut(&w, b) < s.max_ncut => {
                stack.push(r.start + b..r.end);
                stack.push(r.start..r.start + b);
            }
            _ => out.push(r),
        }
    }
    out.sort_by_key(|r| r.start);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The banded time-cut scan agrees with the dense normalised cut.
    #[test]
    fn banded_time_cut_matches_the_dense_scan() {
        let n = 40;
        let band = 4;
        let p: Vec<Vec<f64>> = (0..n)
            .map(|t| (1..=band).take_while(|k| t + k < n).map(|k| if (t < 17) == (t + k < 17) { 0.9 / k as f64 } else { 0.05 }).collect())
            .collect();
        let g = SectionGraph { p };
        let w = g.dense(0..n);
        let dense = (5..n - 5).min_by(|&a, &b| normalised_cut(&w, a).total_cmp(&normalised_cut(&w, b))).unwrap();
        assert_eq!(g.weakest_time_cut(0..n, 5), dense);
        assert_eq!(dense, 17);
    }
}

//! *estimate-measurement-class* (eq. 9): static echoes are the peaks of the summed density of
//! a section's poses, ξ^Λ_τ = find-peaks Σ_{t∈τ} p(Λ_t | ξ_t), removed from each pose's set.
//!
//! A first-order echo moves by about one step from pose to pose; a static one does not, so it
//! piles up in the section's sum. The sum uses unit-height Gaussians of width √2·σz (two noisy
//! copies of one distance differ by σz√2), so a peak's height counts (about) the poses that
//! have the echo. A peak is static when it reaches `min_share` of the section's poses and at
//! least `min_poses`; at each pose of the section the echoes within `gate`·σz of a static peak
//! are classed static. False positives (uniform, independent between poses) rarely pile up.

use crate::sections::density::{Grid, gaussian_sum};
use std::ops::Range;

/// Settings of the static-echo classification.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClassSettings {
    /// Share of a section's poses an echo must appear in (default 0.5).
    pub min_share: f64,
    /// Fewest poses (default 2).
    pub min_poses: f64,
    /// Echoes within gate·σz of a static peak are static (default 3).
    pub gate: f64,
}

impl Default for ClassSettings {
    fn default() -> Self {
        Self {
            min_share: 0.5,
            min_poses: 2.0,
            gate: 3.0,
        }
    }
}

/// Static distances of each section, and per pose the first-order (non-static) echoes.
#[derive(Debug, Clone, PartialEq)]
pub struct Classified {
    /// ξ^Λ per section.
    pub static_per_section: Vec<Vec<f64>>,
    /// ξ^z per pose.
    pub first_order: Vec<Vec<f64>>,
}

/// Classifies the echoes of each section.
pub fn classify(
    echoes: &[Vec<f64>],
    sections: &[Range<usize>],
    sigma_z_m: f64,
    range_m: f64,
    s: &ClassSettings,
) -> Classified {
    let grid = Grid::new(range_m, sigma_z_m, 20_000);
    let width = std::f64::consts::SQRT_2 * sigma_z_m;
    let mut first_order = echoes.to_vec();
    let mut static_per_section = Vec::new();
    for r in sections {
        let mut sum = vec![0.0; grid.len];
        for t in r.clone() {
            for (a, b) in sum.iter_mut().zip(gaussian_sum(&echoes[t], width, grid)) {
                *a += b;
            }
        }
        // Expected height of a peak present at every pose: E[exp(−e²/(4σz²))], e ~ N(0, σz²).
        let per_pose = (2.0f64 / 3.0).sqrt();
        let need = (s.min_share * r.len() as f64).max(s.min_poses) * per_pose;
        let mut peaks = Vec::new();
        for g in 1..grid.len.saturating_sub(1) {
            if sum[g] >= need && sum[g] >= sum[g - 1] && sum[g] > sum[g + 1] {
                peaks.push(grid.at(g));
            }
        }
        for t in r.clone() {
            first_order[t]
                .retain(|&xi| !peaks.iter().any(|&p| (xi - p).abs() <= s.gate * sigma_z_m));
        }
        static_per_section.push(peaks);
    }
    Classified {
        static_per_section,
        first_order,
    }
}

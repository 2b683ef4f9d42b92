//! Per-pose densities over echo distance (Algorithm 2, first loop):
//! p(Λ_t | ξ_t) = Σ_n N(μ = ξ_n, σ² = Σz), on a grid over the sensing range.
//!
//! Each density is normalised and floored (a share `floor` of a uniform density is mixed in),
//! so that log(p/q) stays finite where one pose has an echo and the other has none.

/// A grid over [0, range_m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Spacing in m.
    pub step_m: f64,
    /// Number of points.
    pub len: usize,
}

impl Grid {
    /// A grid of spacing σz/2 over [0, range_m], at most `max_len` points.
    pub fn new(range_m: f64, sigma_z_m: f64, max_len: usize) -> Self {
        let step = (sigma_z_m / 2.0).max(range_m / max_len as f64);
        Self { step_m: step, len: (range_m / step).ceil() as usize + 1 }
    }

    /// Position of point g.
    pub fn at(&self, g: usize) -> f64 {
        g as f64 * self.step_m
    }
}

/// Sum of unit-height Gaussians of standard deviation `sigma_m` at `echoes`, on `grid`.
pub fn gaussian_sum(echoes: &[f64], sigma_m: f64, grid: Grid) -> Vec<f64> {
    let mut out = vec![0.0; grid.len];
    let reach = (4.0 * sigma_m / grid.step_m).ceil() as i64;
    for &xi in echoes {
        let c = (xi / grid.step_m).round() as i64;
        for g in (c - reach).max(0)..=(c + reach).min(grid.len as i64 - 1) {
            let d = grid.at(g as usize) - xi;
            out[g as usize] += (-0.5 * d * d / (sigma_m * sigma_m)).exp();
        }
    }
    out
}

/// The normalised, floored density of one pose.
pub fn density(echoes: &[f64], sigma_z_m: f64, grid: Grid, floor: f64) -> Vec<f64> {
    let mut p = gaussian_sum(echoes, sigma_z_m, grid);
    let total: f64 = p.iter().sum();
    let uniform = 1.0 / grid.len as f64;
    for v in &mut p {
        *v = if total > 0.0 { (1.0 - floor) * *v / total + floor * uniform } else { uniform };
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn densities_sum_to_one_and_are_positive() {
        let grid = Grid::new(30.0, 0.1, 5000);
        let p = density(&[3.0, 7.5], 0.1, grid, 1e-3);
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        assert!(p.iter().all(|&v| v > 0.0));
        let q = density(&[], 0.1, grid, 1e-3);
        assert!((q[0] - 1.0 / grid.len as f64).abs() < 1e-15);
    }
}

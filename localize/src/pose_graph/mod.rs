//! The 1-D pose graph and its robust optimisation.
//!
//! Unknowns x_0..x_{n−1} (positions along the pipe). Edges are linear: an odometry edge says
//! x_t − x_{t−1} = u_t (σ = σu), a relative edge x_j − x_i = u^z_ij (σ from the correlation), a
//! prior x_t = value. The least-squares solution solves the banded normal equations
//! (no Gauss–Newton is needed: the problem is linear). Relative edges may be outliers; they are
//! weighted by graduated non-convexity with a truncated least-squares loss ([`gnc`]).

pub mod banded;
pub mod gnc;

use banded::BandedMatrix;

/// A relative constraint x_j − x_i = value with standard deviation sigma.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// Earlier pose.
    pub i: usize,
    /// Later pose.
    pub j: usize,
    /// Measured x_j − x_i in m.
    pub value: f64,
    /// Standard deviation in m.
    pub sigma: f64,
}

/// An absolute constraint x_t = value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prior {
    /// Pose.
    pub t: usize,
    /// Position in m.
    pub value: f64,
    /// Standard deviation in m.
    pub sigma: f64,
}

/// A pose graph.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PoseGraph {
    /// Number of poses.
    pub n: usize,
    /// Trusted edges (odometry).
    pub fixed: Vec<Edge>,
    /// Edges that may be outliers (relative poses from echoes).
    pub robust: Vec<Edge>,
    /// Priors.
    pub priors: Vec<Prior>,
}

/// A weighted least-squares solution.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Positions.
    pub x: Vec<f64>,
    /// Marginal standard deviation of each position.
    pub sigma: Vec<f64>,
}

impl PoseGraph {
    fn bandwidth(&self) -> usize {
        self.fixed.iter().chain(&self.robust).map(|e| e.j.abs_diff(e.i)).max().unwrap_or(0).max(1)
    }

    /// Solves with weight `w[k]` ∈ [0, 1] on robust edge k; None if the system is singular
    /// (no prior, or disconnected poses).
    pub fn solve(&self, w: &[f64], with_sigma: bool) -> Option<Solution> {
        let n = self.n;
        let mut h = BandedMatrix::zeros(n, self.bandwidth());
        let mut g = vec![0.0; n];
        let mut add_edge = |e: &Edge, weight: f64| {
            let k = weight / (e.sigma * e.sigma);
            h.add(e.i, e.i, k);
            h.add(e.j, e.j, k);
            h.add(e.i, e.j, -k);
            g[e.j] += k * e.value;
            g[e.i] -= k * e.value;
        };
        for e in &self.fixed {
            add_edge(e, 1.0);
        }
        for (e, &wk) in self.robust.iter().zip(w) {
            if wk > 0.0 {
                add_edge(e, wk);
            }
        }
        for p in &self.priors {
            let k = 1.0 / (p.sigma * p.sigma);
            h.add(p.t, p.t, k);
            g[p.t] += k * p.value;
        }
        let l = h.cholesky()?;
        let x = l.cholesky_solve(&g);
        let sigma = if with_sigma {
            (0..n)
                .map(|t| {
                    let mut e = vec![0.0; n];
                    e[t] = 1.0;
                    l.cholesky_solve(&e)[t].max(0.0).sqrt()
                })
                .collect()
        } else {
            Vec::new()
        };
        Some(Solution { x, sigma })
    }

    /// Normalised residual of robust edge k at `x`.
    pub fn residual(&self, k: usize, x: &[f64]) -> f64 {
        let e = &self.robust[k];
        (x[e.j] - x[e.i] - e.value) / e.sigma
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Odometry with both ends known has a closed form: the closure error spread along the
    /// chain in proportion to each step's variance (equal here, so evenly).
    #[test]
    fn odometry_with_both_ends_matches_the_closed_form() {
        let u = [2.0, 2.5, 1.5, 3.0, 2.0];
        let n = u.len() + 1;
        let mut g = PoseGraph { n, ..Default::default() };
        for (t, &ut) in u.iter().enumerate() {
            g.fixed.push(Edge { i: t, j: t + 1, value: ut, sigma: 0.5 });
        }
        g.priors.push(Prior { t: 0, value: 0.0, sigma: 1e-6 });
        g.priors.push(Prior { t: n - 1, value: 10.0, sigma: 1e-6 });
        let s = g.solve(&[], true).unwrap();
        let closure = 10.0 - u.iter().sum::<f64>();
        let mut x = 0.0;
        for t in 1..n {
            x += u[t - 1] + closure / u.len() as f64;
            assert!((s.x[t] - x).abs() < 1e-6, "{t}: {} vs {x}", s.x[t]);
        }
        // The middle pose is the least certain: σ² of a bridge, 0.25·t(n−1−t)/(n−1).
        let t = 2.0;
        let expected = (0.25 * t * (5.0 - t) / 5.0f64).sqrt();
        assert!((s.sigma[2] - expected).abs() < 1e-6);
    }

    #[test]
    fn no_prior_is_singular() {
        let g = PoseGraph { n: 2, fixed: vec![Edge { i: 0, j: 1, value: 1.0, sigma: 1.0 }], ..Default::default() };
        assert!(g.solve(&[], false).is_none());
    }
}

//! The 1-D pose graph and its robust optimisation.
//!
//! Unknowns are positions along the pipe: of the robot's poses, and (for the joint
//! localizer) of landmarks. Every factor is linear: an edge says x_j − x_i = value (odometry
//! between poses, σ = σu; a relative pose from the echoes; an echo, which ties a pose to a
//! landmark), a prior x_t = value. The least-squares solution solves the normal equations — no
//! Gauss–Newton is needed, the problem is linear. Edges that may be outliers are weighted by
//! graduated non-convexity with a truncated least-squares loss ([`gnc`]).
//!
//! The normal equations are sparse: each variable is tied to those within sensing range of
//! it. Ordered by position (`order_by`), they fit a narrow envelope ([`envelope`]), so the
//! factorisation and the marginal variances (its selected inverse) cost time and memory
//! linear in the survey's length.

pub mod envelope;
pub mod gnc;

use envelope::Envelope;

/// A relative constraint x_j − x_i = value with standard deviation sigma.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// One variable.
    pub i: usize,
    /// The other.
    pub j: usize,
    /// Measured x_j − x_i in m.
    pub value: f64,
    /// Standard deviation in m.
    pub sigma: f64,
}

/// An absolute constraint x_t = value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prior {
    /// Variable.
    pub t: usize,
    /// Position in m.
    pub value: f64,
    /// Standard deviation in m.
    pub sigma: f64,
}

/// A pose graph.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PoseGraph {
    /// Number of variables.
    pub n: usize,
    /// Trusted edges (odometry).
    pub fixed: Vec<Edge>,
    /// Edges that may be outliers (relative poses and echoes).
    pub robust: Vec<Edge>,
    /// Priors.
    pub priors: Vec<Prior>,
    /// Approximate positions of the variables, by which they are ordered for the
    /// factorisation (None: by index, right for a chain of poses).
    pub order_by: Option<Vec<f64>>,
}

/// A weighted least-squares solution.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Positions.
    pub x: Vec<f64>,
    /// Marginal standard deviation of each position (empty unless asked for).
    pub sigma: Vec<f64>,
}

impl PoseGraph {
    /// The order in which variables enter the factorisation: `order[k]` is the variable at
    /// position k.
    fn order(&self) -> Vec<usize> {
        let mut order: Vec<usize> = (0..self.n).collect();
        if let Some(pos) = &self.order_by {
            order.sort_by(|&a, &b| pos[a].total_cmp(&pos[b]).then(a.cmp(&b)));
        }
        order
    }

    /// The rank of every variable in the factorisation order.
    fn ranks(&self) -> Vec<usize> {
        let mut rank = vec![0; self.n];
        for (k, &v) in self.order().iter().enumerate() {
            rank[v] = k;
        }
        rank
    }

    /// The first column of every row of the envelope the edges give.
    fn envelope_first<'a>(&self, rank: &[usize], edges: impl Iterator<Item = &'a Edge>) -> Vec<usize> {
        let mut first: Vec<usize> = (0..self.n).collect();
        for e in edges {
            let (a, b) = (rank[e.i], rank[e.j]);
            let (hi, lo) = if a >= b { (a, b) } else { (b, a) };
            first[hi] = first[hi].min(lo);
        }
        first
    }

    /// The cost of a factorisation with every edge active: Σᵢ wᵢ² over the envelope's row
    /// widths (multiply-adds, up to a constant; the selected inverse costs as much).
    pub fn factorisation_cost(&self) -> u64 {
        let first = self.envelope_first(&self.ranks(), self.fixed.iter().chain(&self.robust));
        first.iter().enumerate().map(|(i, &f)| ((i - f + 1) as u64).pow(2)).sum()
    }

    /// Solves with weight `w[k]` ∈ [0, 1] on robust edge k; None if the system is singular
    /// (a variable that no factor ties to a prior). Marginal σ are computed only when
    /// `with_sigma`.
    pub fn solve(&self, w: &[f64], with_sigma: bool) -> Option<Solution> {
        let n = self.n;
        let rank = self.ranks();
        let active = self.fixed.iter().map(|e| (e, 1.0)).chain(self.robust.iter().zip(w.iter().copied()).filter(|(_, wk)| *wk > 0.0));
        let first = self.envelope_first(&rank, active.clone().map(|(e, _)| e));
        let mut h = Envelope::zeros(first);
        let mut g = vec![0.0; n];
        for (e, weight) in active {
            let k = weight / (e.sigma * e.sigma);
            let (a, b) = (rank[e.i], rank[e.j]);
            h.add(a, a, k);
            h.add(b, b, k);
            h.add(a, b, -k);
            g[b] += k * e.value;
            g[a] -= k * e.value;
        }
        for p in &self.priors {
            let k = 1.0 / (p.sigma * p.sigma);
            h.add(rank[p.t], rank[p.t], k);
            g[rank[p.t]] += k * p.value;
        }
        let l = h.cholesky()?;
        let y = l.cholesky_solve(&g);
        let x = (0..n).map(|v| y[rank[v]]).collect();
        let sigma = if with_sigma {
            let z = l.selected_inverse();
            (0..n).map(|v| z.get(rank[v], rank[v]).max(0.0).sqrt()).collect()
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

    /// Poses and a landmark in any variable order give the dense least-squares answer: two
    /// poses 2 m apart see a reflector 5 m and 3 m ahead; the landmark's variable comes first.
    #[test]
    fn landmarks_ordered_by_position_solve_like_the_dense_normal_equations() {
        // Variables: 0 = landmark p, 1 = x0, 2 = x1. Echo edges p − x = ξ.
        let mut g = PoseGraph { n: 3, order_by: Some(vec![5.0, 0.0, 2.0]), ..Default::default() };
        g.priors.push(Prior { t: 1, value: 0.0, sigma: 1e-6 });
        g.fixed.push(Edge { i: 1, j: 2, value: 2.2, sigma: 0.5 });
        g.robust.push(Edge { i: 1, j: 0, value: 5.0, sigma: 0.1 });
        g.robust.push(Edge { i: 2, j: 0, value: 3.0, sigma: 0.1 });
        let s = g.solve(&[1.0, 1.0], true).unwrap();
        // With x0 = 0: p = 5 + e0, x1 = p − 3 − e1; odometry pulls x1 towards 2.2 with σ 0.5,
        // the echoes hold x1 = 2 with σ √2·0.1: the weighted mean.
        let (w_odo, w_echo) = (1.0 / 0.25, 1.0 / 0.02);
        let x1 = (w_odo * 2.2 + w_echo * 2.0) / (w_odo + w_echo);
        assert!((s.x[2] - x1).abs() < 1e-9, "{:?}", s.x);
        assert!((s.sigma[2] - (1.0 / (w_odo + w_echo)).sqrt()).abs() < 1e-9, "{:?}", s.sigma);
    }

    #[test]
    fn no_prior_is_singular() {
        let g = PoseGraph { n: 2, fixed: vec![Edge { i: 0, j: 1, value: 1.0, sigma: 1.0 }], ..Default::default() };
        assert!(g.solve(&[], false).is_none());
    }
}

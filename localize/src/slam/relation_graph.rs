//! The robust pose graph of the paper's two algorithms: odometry plus relative poses found by
//! correlating the echo sets of pose pairs ([`super::relations`]), solved with GNC-TLS.
//!
//! Beyond the paper, it runs refinement passes: with the first solution, relations are
//! searched again in a narrow window around the estimated shift (± 3·1 m, then ± 3·0.3 m) and
//! between poses up to twice as far apart, and the graph is solved again. This is iterated
//! data association (as in ICP); it removes the wide odometry window's ambiguity once the
//! trajectory is roughly right, and it can only use constraints that the echoes support.

use super::relations::{RelationSettings, View, relations};
use super::{Constraints, Input, PaperSettings, Warning, baselines};
use crate::pose_graph::Edge;
use crate::pose_graph::gnc::solve_robust;

/// Prediction uncertainty of the two relation-search rounds around the current estimate, m.
const REFINE_SIGMAS_M: [f64; 2] = [1.0, 0.3];

/// What the relation graph found.
#[derive(Debug, Clone, PartialEq)]
pub struct RelationEstimate {
    /// Positions, m.
    pub x: Vec<f64>,
    /// Marginal σ, m.
    pub sigma: Vec<f64>,
    /// Relations kept and rejected by GNC.
    pub constraints: Constraints,
}

/// Robustly solves odometry plus echo relations: relations in the windows odometry allows,
/// then rounds of relation search around the current estimate, each solved with GNC.
pub fn solve(input: &Input, echoes: &[Vec<f64>], view: View, s: &PaperSettings, warnings: &mut Vec<Warning>) -> RelationEstimate {
    let su = input.sigma_u();
    let mut x = input.dead_reckoning();
    let mut current: Option<RelationEstimate> = None;
    let rounds =
        [(None, s.relations.max_gap), (Some(REFINE_SIGMAS_M[0]), s.relations.max_gap), (Some(REFINE_SIGMAS_M[1]), 2 * s.relations.max_gap)];
    let rounds_len = rounds.len();
    for (pass, (sd, gap)) in rounds.into_iter().enumerate() {
        let prior = x.clone();
        // First round: the odometry's own uncertainty, σu·√(j − i); then a fixed σ around the estimate.
        let pred = move |i: usize, j: usize| (prior[j] - prior[i], sd.unwrap_or(su * ((j - i) as f64).sqrt()));
        let rel = relations(echoes, view, input.sigma_z_m, &pred, &RelationSettings { max_gap: gap, ..s.relations });
        let mut g = input.base_graph();
        g.robust = rel.iter().map(|r| Edge { i: r.i, j: r.j, value: r.shift_m, sigma: r.sigma_m }).collect();
        match solve_robust(&g, s.gnc, pass + 1 == rounds_len) {
            Some(sol) => {
                let rejected = sol.weights.iter().filter(|&&w| w == 0.0).count();
                x = sol.solution.x.clone();
                current = Some(RelationEstimate {
                    x: sol.solution.x,
                    sigma: sol.solution.sigma,
                    constraints: Constraints { used: g.robust.len() - rejected, rejected },
                });
            }
            None => {
                warnings.push(Warning::SingularPass { pass: pass + 1 });
                break;
            }
        }
    }
    match current {
        Some(mut c) if c.constraints.used > 0 => {
            if c.sigma.len() != c.x.len() {
                // A later round failed before the marginals were computed: report dead-reckoning σ.
                c.sigma = (0..c.x.len()).map(|t| su * (t as f64).sqrt()).collect();
            }
            c
        }
        _ => {
            warnings.push(Warning::NoEchoConstraint);
            let (x, sigma) = baselines::odometry_with_ends(input);
            RelationEstimate { x, sigma, constraints: Constraints::default() }
        }
    }
}

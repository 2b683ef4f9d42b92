//! The measurement model p(z_t | x_t) of the paper (Section III-D): the echo distances a robot
//! at x expects from a map M = {M_c, M_l}.
//!
//! Three sets, all one-way distances ξ = c·κ/2:
//! * direct echoes from every feature on the main pipe, |m − x|;
//! * echoes from the far end of each lateral (l > 0), |m − x| + l;
//! * static (second-order) echoes between a feature on each side of the robot
//!   (m₁ < x < m₂), (m₂ − m₁) + n₁l₁ + n₂l₂ with n ∈ {0, 1}; they do not move with x.
//!
//! Each set is a set: equal values are listed once, in the order the paper lists them
//! (by (n₁, n₂) ∈ {(0,0), (1,0), (0,1), (1,1)}, then by m₁, then by m₂).

/// A map along a pipe: positions and lateral lengths (0 for manholes), paper eq. 3. The one
/// map type of the project: the measurement model's, the truth file's (`truth.json`'s `map`)
/// and, through `RouteMap::pipe_map` (sim), the simulator's route map without its ids.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PipeMap {
    /// M_c in m.
    pub positions_m: Vec<f64>,
    /// M_l in m.
    pub lateral_lengths_m: Vec<f64>,
}

/// Values closer than this (m) count as equal when building the sets.
const SAME_M: f64 = 1e-9;

fn push_unique(out: &mut Vec<f64>, v: f64) {
    if !out.iter().any(|&u| (u - v).abs() < SAME_M) {
        out.push(v);
    }
}

impl PipeMap {
    /// A map from positions and lateral lengths (same length).
    pub fn new(positions_m: Vec<f64>, lateral_lengths_m: Vec<f64>) -> Self {
        assert_eq!(positions_m.len(), lateral_lengths_m.len(), "positions and lateral lengths must pair up");
        Self { positions_m, lateral_lengths_m }
    }

    fn features(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.positions_m.iter().copied().zip(self.lateral_lengths_m.iter().copied())
    }

    /// Direct echoes {|m − x|}.
    pub fn direct(&self, x: f64) -> Vec<f64> {
        let mut out = Vec::new();
        for (m, _) in self.features() {
            push_unique(&mut out, (m - x).abs());
        }
        out
    }

    /// Lateral far-end echoes {|m − x| + l : l > 0}.
    pub fn lateral_far_ends(&self, x: f64) -> Vec<f64> {
        let mut out = Vec::new();
        for (m, l) in self.features().filter(|&(_, l)| l > 0.0) {
            push_unique(&mut out, (m - x).abs() + l);
        }
        out
    }

    /// Static echoes {(m₂ − m₁) + n₁l₁ + n₂l₂ : m₁ < x < m₂}.
    pub fn static_echoes(&self, x: f64) -> Vec<f64> {
        let left: Vec<(f64, f64)> = self.features().filter(|&(m, _)| m < x).collect();
        let right: Vec<(f64, f64)> = self.features().filter(|&(m, _)| m > x).collect();
        let mut out = Vec::new();
        for (n1, n2) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
            for &(m1, l1) in &left {
                for &(m2, l2) in &right {
                    push_unique(&mut out, (m2 - m1) + n1 * l1 + n2 * l2);
                }
            }
        }
        out
    }

    /// All first-order echoes (direct and lateral far ends).
    pub fn first_order(&self, x: f64) -> Vec<f64> {
        let mut out = self.direct(x);
        for v in self.lateral_far_ends(x) {
            push_unique(&mut out, v);
        }
        out
    }

    /// Every expected echo: first-order and, if `with_static`, static.
    pub fn expected(&self, x: f64, with_static: bool) -> Vec<f64> {
        let mut out = self.first_order(x);
        if with_static {
            for v in self.static_echoes(x) {
                push_unique(&mut out, v);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9)
    }

    /// The preprint's worked example (Section III-D), in the paper's order.
    #[test]
    fn preprint_worked_example() {
        let map = PipeMap::new(vec![0.0, 7.0, 15.0, 25.0], vec![0.0, 2.0, 2.0, 0.0]);
        assert!(close(&map.direct(10.0), &[10.0, 3.0, 5.0, 15.0]));
        assert!(close(&map.lateral_far_ends(10.0), &[5.0, 7.0]));
        assert!(close(&map.static_echoes(10.0), &[15.0, 25.0, 8.0, 18.0, 10.0, 20.0, 17.0, 12.0]));
    }

    /// The journal version's worked example (anchors.md).
    #[test]
    fn journal_worked_example() {
        let map = PipeMap::new(vec![0.0, 21.6, 27.6], vec![0.0, 2.2, 0.0]);
        assert!(close(&map.direct(6.5), &[6.5, 15.1, 21.1]));
        assert!(close(&map.lateral_far_ends(6.5), &[17.3]));
        let mut s = map.static_echoes(6.5);
        s.sort_by(f64::total_cmp);
        assert!(close(&s, &[21.6, 23.8, 27.6]));
    }

    #[test]
    fn static_echoes_do_not_move_between_two_features() {
        let map = PipeMap::new(vec![0.0, 7.0, 15.0, 25.0], vec![0.0, 2.0, 2.0, 0.0]);
        assert!(close(&map.static_echoes(8.0), &map.static_echoes(14.0)));
        assert!(!close(&map.static_echoes(6.0), &map.static_echoes(8.0)));
    }
}

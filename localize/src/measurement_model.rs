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
pub const SAME_M: f64 = 1e-9;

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

    /// A long route's map, as the localization benchmarks draw it: a manhole at 0 and at
    /// `length_m`, and between them a lateral every 8–16 m, 1–5 m long, both spans drawn
    /// uniformly from `uniform` (draws in [0, 1), two per lateral and one for the spacing
    /// that ends the route), so that a caller's random stream goes on where the map left it.
    pub fn laterals_every_8_to_16_m(length_m: f64, mut uniform: impl FnMut() -> f64) -> Self {
        let (mut m, mut l) = (vec![0.0], vec![0.0]);
        let mut x = 0.0;
        loop {
            x += 8.0 + uniform() * 8.0;
            if x >= length_m {
                break;
            }
            m.push(x);
            l.push(1.0 + uniform() * 4.0);
        }
        m.push(length_m);
        l.push(0.0);
        Self::new(m, l)
    }

    /// The map cut to the features within `range_m` of `x`, in their order. Only those can
    /// give an echo within `range_m` there (a static's two features lie on either side of the
    /// robot, less than its distance apart), so its echoes within range, and their order, are
    /// the whole map's, at a cost that does not grow with the route's length.
    pub fn near(&self, x: f64, range_m: f64) -> Self {
        let (positions, lengths) = self.features().filter(|(m, _)| (m - x).abs() <= range_m).unzip();
        Self::new(positions, lengths)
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
    fn cut_to_the_features_within_range_a_map_gives_every_echo_within_range_in_order() {
        let map = PipeMap::new(vec![0.0, 11.0, 24.5, 38.0, 52.5, 64.0, 75.0], vec![0.0, 2.0, 3.5, 1.5, 5.0, 2.5, 0.0]);
        for x in [0.5, 20.0, 40.0, 70.0] {
            let within = |e: Vec<f64>| -> Vec<f64> { e.into_iter().filter(|&d| d <= 20.0).collect() };
            assert_eq!(within(map.near(x, 20.0).expected(x, true)), within(map.expected(x, true)), "at {x}");
            assert!(map.near(x, 20.0).positions_m.len() < map.positions_m.len());
        }
    }

    #[test]
    fn a_long_routes_laterals_lie_8_to_16_m_apart_and_are_1_to_5_m_long() {
        // Uniform draws spread over [0, 1): each bound is met, none passed.
        let mut k = 0u32;
        let map = PipeMap::laterals_every_8_to_16_m(500.0, || {
            k += 1;
            (k * 37 % 100) as f64 / 100.0
        });
        let (m, l) = (&map.positions_m, &map.lateral_lengths_m);
        assert_eq!((m[0], l[0], *m.last().unwrap(), *l.last().unwrap()), (0.0, 0.0, 500.0, 0.0));
        for w in m[..m.len() - 1].windows(2) {
            assert!((8.0..16.0).contains(&(w[1] - w[0])), "{w:?}");
        }
        assert!(l[1..l.len() - 1].iter().all(|v| (1.0..5.0).contains(v)));
        assert!(m.len() > 500 / 16);
    }

    #[test]
    fn static_echoes_do_not_move_between_two_features() {
        let map = PipeMap::new(vec![0.0, 7.0, 15.0, 25.0], vec![0.0, 2.0, 2.0, 0.0]);
        assert!(close(&map.static_echoes(8.0), &map.static_echoes(14.0)));
        assert!(!close(&map.static_echoes(6.0), &map.static_echoes(8.0)));
    }
}

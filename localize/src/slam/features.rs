//! *estimate-feature-positions* (Algorithm 3): (x, l) hypotheses from a pose's echoes.
//!
//! For a pose at x̂, an echo ξ lies on the lines x = x̂ ± (ξ − l), l ≥ 0. A lateral is a pair of
//! echoes from one junction: its near end at |m − x̂| and its far end at |m − x̂| + l. So every
//! pair ξ₁ < ξ₂ with ξ₂ − ξ₁ ≤ `max_lateral_m` gives the hypotheses (x̂ ± ξ₁, ξ₂ − ξ₁); every
//! echo alone gives (x̂ ± ξ, 0) (a manhole, or a lateral seen from one side). Hypotheses are
//! kept relative to the pose (r = x − x̂), so they can be compared between poses whose
//! positions are not yet known.

/// A feature hypothesis relative to its pose: along the pipe r (m) and lateral length l (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hypothesis {
    /// Position relative to the pose, m.
    pub r: f64,
    /// Lateral length, m.
    pub l: f64,
}

/// The (x, l) hypotheses of one echo set (Advanced algorithm).
pub fn hypotheses(echoes: &[f64], max_lateral_m: f64) -> Vec<Hypothesis> {
    let mut z = echoes.to_vec();
    z.sort_by(f64::total_cmp);
    let mut out = Vec::new();
    for (a, &x1) in z.iter().enumerate() {
        for side in [-1.0, 1.0] {
            out.push(Hypothesis { r: side * x1, l: 0.0 });
        }
        for &x2 in &z[a + 1..] {
            let l = x2 - x1;
            if l > max_lateral_m {
                break;
            }
            for side in [-1.0, 1.0] {
                out.push(Hypothesis { r: side * x1, l });
            }
        }
    }
    out
}

/// The mirrored echo set {−ξ, ξ} (Simple algorithm): every echo on both sides, l = 0.
pub fn mirrored(echoes: &[f64]) -> Vec<Hypothesis> {
    echoes.iter().flat_map(|&x| [Hypothesis { r: -x, l: 0.0 }, Hypothesis { r: x, l: 0.0 }]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lateral_gives_its_position_and_length() {
        // Robot at 10, lateral of 2 m at 15: echoes 5 and 7.
        let h = hypotheses(&[5.0, 7.0], 10.0);
        assert!(h.iter().any(|p| (p.r - 5.0).abs() < 1e-12 && (p.l - 2.0).abs() < 1e-12));
        assert_eq!(h.len(), 2 + 2 + 2);
        assert_eq!(hypotheses(&[5.0, 17.0], 10.0).len(), 4);
    }
}

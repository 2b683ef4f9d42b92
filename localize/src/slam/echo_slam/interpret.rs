//! The map as a product: the physical features the solved point tracks reveal.
//!
//! Point tracks are virtual reflectors; only some are physical. The rules, from the geometry
//! of echo paths ([`super`]):
//! * a track the robot was heard from on both sides of is a reflector on the route at p (a
//!   junction, a blockage, a joint, a manhole the robot passes): it is crossed;
//! * the nearest track behind the first pose and the nearest beyond the last pose are the
//!   route's ends; farther ones beyond the ends are their images (echoes that bounced off an
//!   end);
//! * a lateral at a crossed reflector m with length l shows its far end as a track at m + l
//!   heard only while the robot is before m (it ends where the robot crosses m), and as one at
//!   m − l heard only after m (it starts there). A detour copy of a farther feature also ends or
//!   starts at m, but lies farther, and other paths the crossing hides end at m too: when both
//!   sides have such tracks the far end is the nearest pair at the same l (within twice the
//!   tolerance), and l is their mean; when one side has, its nearest gives l.
//!
//! Every other track (statics, detour copies, images, higher orders) explains echoes but is not
//! a feature.

use super::batch::Solved;
use crate::slam::map::{FeatureKind, MappedFeature};

/// A track's summary: position, σ, the poses it was heard from ahead and behind.
struct Summary {
    p: f64,
    sigma: f64,
    ahead: Vec<f64>,
    behind: Vec<f64>,
}

impl Summary {
    fn crossed(&self) -> bool {
        !self.ahead.is_empty() && !self.behind.is_empty()
    }
    /// The detection rate over the poses of the driven span within the farthest heard range.
    fn heard_share(&self, x: &[f64]) -> f64 {
        let heard = (self.ahead.len() + self.behind.len()) as f64;
        let reach = self.ahead.iter().chain(&self.behind).map(|&xp| (self.p - xp).abs()).fold(0.0, f64::max);
        let lo = self.ahead.iter().chain(&self.behind).copied().fold(f64::INFINITY, f64::min);
        let hi = self.ahead.iter().chain(&self.behind).copied().fold(f64::NEG_INFINITY, f64::max);
        let could = x.iter().filter(|&&v| v >= lo - 1e-9 && v <= hi + 1e-9 && (self.p - v).abs() <= reach + 1e-9).count().max(1) as f64;
        (heard / could).min(1.0)
    }
}

/// The features of a solved survey, sorted by position.
pub fn features(solved: &Solved, min_hits: usize, tolerance_m: f64) -> Vec<MappedFeature> {
    let x = &solved.x;
    let sums: Vec<Summary> = solved
        .tracks
        .iter()
        .filter(|t| t.observations.len() >= min_hits)
        .map(|t| {
            let (mut ahead, mut behind) = (Vec::new(), Vec::new());
            for o in &t.observations {
                if o.side > 0.0 { ahead.push(x[o.pose]) } else { behind.push(x[o.pose]) }
            }
            Summary { p: t.p, sigma: t.sigma, ahead, behind }
        })
        .collect();
    let (x_first, x_last) = (x[0], x[x.len() - 1]);
    let mut out: Vec<MappedFeature> = Vec::new();
    let reflector = |s: &Summary| MappedFeature {
        kind: FeatureKind::Reflector,
        x_m: s.p,
        l_m: 0.0,
        sigma_x_m: Some(s.sigma),
        sigma_l_m: None,
        probability: s.heard_share(x),
        matched: None,
    };
    // The route's ends: the nearest track beyond each end of the driven span.
    let start = sums.iter().filter(|s| s.p <= x_first + tolerance_m && s.ahead.is_empty()).max_by(|a, b| a.p.total_cmp(&b.p));
    let end = sums.iter().filter(|s| s.p >= x_last - tolerance_m && s.behind.is_empty()).min_by(|a, b| a.p.total_cmp(&b.p));
    out.extend(start.into_iter().chain(end).map(reflector));
    for m in sums.iter().filter(|s| s.crossed()) {
        // Candidate far ends on side `dir` of the junction (+1: before it, at m + l, heard only
        // ahead and only from poses before m; −1: after it, at m − l, heard only behind and only
        // from poses after m), the pose nearest m within reach of it. Each as (l, σ), nearest
        // first. (Both sides compare as `dir`·value against `dir`·bound, so that each is the
        // same comparison, rounding included, as written out for its side.)
        let reach = 3.0 * tolerance_m.max(2.5);
        let candidates = |dir: f64| {
            let mut c: Vec<(f64, f64)> = sums
                .iter()
                .filter(|s| {
                    let (heard, other) = if dir > 0.0 { (&s.ahead, &s.behind) } else { (&s.behind, &s.ahead) };
                    other.is_empty()
                        && dir * s.p > dir * m.p + tolerance_m
                        && heard.iter().all(|&xp| dir * xp <= dir * m.p + tolerance_m)
                        && heard.iter().map(|&xp| dir * xp).fold(f64::NEG_INFINITY, f64::max) >= dir * m.p - reach
                })
                .map(|s| (dir * (s.p - m.p), s.sigma))
                .collect();
            c.sort_by(|a, b| a.0.total_cmp(&b.0));
            c
        };
        let (before, after) = (candidates(1.0), candidates(-1.0));
        match far_end(&before, &after, tolerance_m) {
            Some(ls) => {
                let l = ls.iter().map(|v| v.0).sum::<f64>() / ls.len() as f64;
                let sl = (ls.iter().map(|v| v.1 * v.1).sum::<f64>() / (ls.len() * ls.len()) as f64 + m.sigma * m.sigma).sqrt();
                out.push(MappedFeature { kind: FeatureKind::Lateral, l_m: l, sigma_l_m: Some(sl), ..reflector(m) });
            }
            None => out.push(reflector(m)),
        }
    }
    out.sort_by(|a, b| a.x_m.total_cmp(&b.x_m).then(a.l_m.total_cmp(&b.l_m)));
    out.dedup_by(|a, b| (a.x_m - b.x_m).abs() < tolerance_m && (a.l_m - b.l_m).abs() < tolerance_m);
    out
}

/// A lateral's far end among the candidates before and after its junction (each (l, σ), nearest
/// first): the far end shows on both sides at the same l, so when both sides have candidates it
/// is the nearest pair that agrees within 2·`tolerance_m` and holds the nearest candidate of one
/// side (a nearer candidate on one side — the end of another path that the crossing hid — has no
/// partner on the other; a pair farther on both sides is a symmetry of other paths, such as a
/// detour copy and its mirror in the junction); with candidates on
/// one side only, the nearest (detour copies lie farther). A pair at 2l with a candidate at l on
/// either side is the far end's second round trip, and the candidates at l give it. None when
/// both sides have candidates and no pair agrees.
fn far_end(before: &[(f64, f64)], after: &[(f64, f64)], tolerance_m: f64) -> Option<Vec<(f64, f64)>> {
    match (before.first(), after.first()) {
        (None, None) => None,
        (Some(&b), None) => Some(vec![b]),
        (None, Some(&a)) => Some(vec![a]),
        _ => {
            let (b, a) = before
                .iter()
                .enumerate()
                .flat_map(|(i, &b)| after.iter().enumerate().map(move |(j, &a)| (i, b, j, a)))
                .filter(|&(i, b, j, a)| (i == 0 || j == 0) && (b.0 - a.0).abs() <= 2.0 * tolerance_m)
                .map(|(_, b, _, a)| (b, a))
                .min_by(|x, y| (x.0.0 + x.1.0).total_cmp(&(y.0.0 + y.1.0)))?;
            // The wave rings in the branch: its far end echoes again at 2l, on both sides. A
            // pair at 2l with a candidate at l is that second round trip.
            // (Within 3σ of the two estimates: a nearer track of another path can lie within the
            // tolerance of l by chance.)
            let (half, half_var) = ((b.0 + a.0) / 4.0, (b.1 * b.1 + a.1 * a.1) / 16.0);
            let fundamental: Vec<(f64, f64)> =
                before.iter().chain(after).copied().filter(|c| (c.0 - half).abs() <= 3.0 * (c.1 * c.1 + half_var).sqrt()).collect();
            Some(if fundamental.is_empty() { vec![b, a] } else { fundamental })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_far_end_is_the_nearest_pair_that_agrees_across_the_junction() {
        // Before the junction a track 6.4 m on (the end of another path, 0.5 m from half of
        // 11.8 but 3.5σ) and the far end at 11.8; after it the far end at 11.8 and a detour copy
        // at 14: the pair is 11.8 / 11.8.
        let (before, after) = ([(6.4, 0.1), (11.8, 0.1)], [(11.8, 0.1), (14.0, 0.1)]);
        assert_eq!(far_end(&before, &after, 0.5), Some(vec![(11.8, 0.1), (11.8, 0.1)]));
        // One side only: its nearest.
        assert_eq!(far_end(&before, &[], 0.5), Some(vec![(6.4, 0.1)]));
        assert_eq!(far_end(&[], &after, 0.5), Some(vec![(11.8, 0.1)]));
        // A pair at 4.4 with a candidate at 2.2 before the junction: the second round trip.
        assert_eq!(far_end(&[(2.25, 0.1), (4.4, 0.1)], &[(4.4, 0.1)], 0.5), Some(vec![(2.25, 0.1)]));
        // A pair that is the nearest on neither side is no far end.
        assert_eq!(far_end(&[(1.0, 0.1), (8.3, 0.1)], &[(3.0, 0.1), (8.3, 0.1)], 0.5), None);
        // Both sides, nothing agrees: no lateral.
        assert_eq!(far_end(&[(6.0, 0.1)], &[(14.0, 0.1)], 0.5), None);
        assert_eq!(far_end(&[], &[], 0.5), None);
    }
}

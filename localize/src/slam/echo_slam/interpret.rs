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
//!   starts at m, but lies farther: the far end is the nearest such track on each side. When
//!   both are found, l is their mean; either alone gives l.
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
        // The far end before the junction: ahead-only, heard only from poses before m.
        let before = sums
            .iter()
            .filter(|s| s.behind.is_empty() && s.p > m.p + tolerance_m && s.ahead.iter().all(|&xp| xp <= m.p + tolerance_m))
            .filter(|s| s.ahead.iter().copied().fold(f64::NEG_INFINITY, f64::max) >= m.p - 3.0 * tolerance_m.max(2.5))
            .min_by(|a, b| a.p.total_cmp(&b.p));
        let after = sums
            .iter()
            .filter(|s| s.ahead.is_empty() && s.p < m.p - tolerance_m && s.behind.iter().all(|&xp| xp >= m.p - tolerance_m))
            .filter(|s| s.behind.iter().copied().fold(f64::INFINITY, f64::min) <= m.p + 3.0 * tolerance_m.max(2.5))
            .max_by(|a, b| a.p.total_cmp(&b.p));
        let ls: Vec<(f64, f64)> = before.map(|b| (b.p - m.p, b.sigma)).into_iter().chain(after.map(|a| (m.p - a.p, a.sigma))).collect();
        let agree = ls.len() < 2 || (ls[0].0 - ls[1].0).abs() <= 2.0 * tolerance_m;
        match (ls.is_empty(), agree) {
            (false, true) => {
                let l = ls.iter().map(|v| v.0).sum::<f64>() / ls.len() as f64;
                let sl = (ls.iter().map(|v| v.1 * v.1).sum::<f64>() / (ls.len() * ls.len()) as f64 + m.sigma * m.sigma).sqrt();
                out.push(MappedFeature { kind: FeatureKind::Lateral, l_m: l, sigma_l_m: Some(sl), ..reflector(m) });
            }
            _ => out.push(reflector(m)),
        }
    }
    out.sort_by(|a, b| a.x_m.total_cmp(&b.x_m).then(a.l_m.total_cmp(&b.l_m)));
    out.dedup_by(|a, b| (a.x_m - b.x_m).abs() < tolerance_m && (a.l_m - b.l_m).abs() < tolerance_m);
    out
}

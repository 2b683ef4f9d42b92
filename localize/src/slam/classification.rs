//! *estimate-measurement-class* (eq. 9): static echoes are the peaks of the summed density of
//! a section's poses, ξ^Λ_τ = find-peaks Σ_{t∈τ} p(Λ_t | ξ_t), removed from each pose's set.
//!
//! A first-order echo moves by about one step from pose to pose; a static one does not, so it
//! piles up in the sum. We evaluate the sum locally: for pose t of section τ, over its
//! neighbours in τ at most `window` poses away, and class an echo static when at least
//! `min_share` of those neighbours have an echo within `gate`·σz of it. The local sum keeps the
//! test valid when a section estimate spans a lateral (then the statics differ between its
//! ends) and its cost linear. The shares are set by chance: echo sets here are dense (forty
//! echoes over 75 m), so one neighbour matches a moving echo by chance with probability about
//! 0.2 at a 2σz gate, and three of four neighbours only with about 0.035, while a true static
//! echo is matched by three of four with probability about 0.9.

use std::ops::Range;

/// Settings of the static-echo classification.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ClassSettings {
    /// Neighbours on each side (default 2).
    pub window: usize,
    /// Share of the neighbours that must have the echo (default 0.75).
    pub min_share: f64,
    /// Match gate in σz (default 2).
    pub gate: f64,
    /// Echoes closer than this come from a reflector next to the robot, whose multiples are
    /// removed (default 2 m; see [`without_near_multiples`]).
    pub near_m: f64,
}

impl Default for ClassSettings {
    fn default() -> Self {
        Self { window: 2, min_share: 0.75, gate: 2.0, near_m: 2.0 }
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

/// Removes reverberation between the robot and a reflector close to it: with an echo at a
/// small distance d (below `near_m`), every echo ξ also returns as ξ + 2d (robot → feature →
/// robot → near reflector → robot → …), a ghost copy that moves with the robot like a real
/// echo but at the wrong distance. Echoes that are another echo plus 2d (within `gate`) are
/// dropped. This matters most at the start and end of a survey, next to a manhole.
pub fn without_near_multiples(echoes: Vec<f64>, near_m: f64, gate: f64) -> Vec<f64> {
    let near: Vec<f64> = echoes.iter().copied().filter(|&d| d < near_m).collect();
    echoes
        .iter()
        .copied()
        .filter(|&xi| !near.iter().any(|&d| echoes.iter().any(|&o| o < xi && (xi - (o + 2.0 * d)).abs() <= gate)))
        .collect()
}

/// Classifies the echoes of each section.
pub fn classify(echoes: &[Vec<f64>], sections: &[Range<usize>], sigma_z_m: f64, s: &ClassSettings) -> Classified {
    let gate = s.gate * sigma_z_m;
    let has = |t: usize, xi: f64| echoes[t].iter().any(|&v| (v - xi).abs() <= gate);
    let mut first_order = Vec::with_capacity(echoes.len());
    let mut static_per_section = Vec::new();
    for r in sections {
        let mut statics: Vec<f64> = Vec::new();
        for t in r.clone() {
            let neighbours: Vec<usize> =
                (t.saturating_sub(s.window).max(r.start)..(t + s.window + 1).min(r.end)).filter(|&u| u != t).collect();
            let need = (s.min_share * neighbours.len() as f64).ceil().max(1.0) as usize;
            let (stat, moving): (Vec<f64>, Vec<f64>) =
                echoes[t].iter().partition(|&&xi| !neighbours.is_empty() && neighbours.iter().filter(|&&u| has(u, xi)).count() >= need);
            statics.extend(stat);
            first_order.push(without_near_multiples(moving, s.near_m, gate));
        }
        statics.sort_by(f64::total_cmp);
        statics.dedup_by(|a, b| (*a - *b).abs() <= gate);
        static_per_section.push(statics);
    }
    Classified { static_per_section, first_order }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measurement_model::PipeMap;

    /// Both worked examples of the paper through the classifier: robots moving between two
    /// features see the static set unchanged and the first-order set moving.
    #[test]
    fn worked_examples_separate_static_from_first_order() {
        for (map, xs) in [
            (PipeMap::new(vec![0.0, 7.0, 15.0, 25.0], vec![0.0, 2.0, 2.0, 0.0]), [8.6, 10.0, 11.3, 12.9, 14.1]),
            (PipeMap::new(vec![0.0, 21.6, 27.6], vec![0.0, 2.2, 0.0]), [4.0, 6.5, 9.1, 11.9, 14.2]),
        ] {
            let echoes: Vec<Vec<f64>> = xs.iter().map(|&x| map.expected(x, true)).collect();
            // No multiples in the measurement model: the near-reflector rule is off here.
            let c = classify(&echoes, &[0..xs.len()], 0.01, &ClassSettings { near_m: 0.0, ..ClassSettings::default() });
            let mut expected_static = map.static_echoes(xs[2]);
            expected_static.sort_by(f64::total_cmp);
            assert_eq!(c.static_per_section[0].len(), expected_static.len(), "{:?} vs {expected_static:?}", c.static_per_section[0]);
            for (a, b) in c.static_per_section[0].iter().zip(&expected_static) {
                assert!((a - b).abs() < 1e-9, "{:?} vs {expected_static:?}", c.static_per_section[0]);
            }
            for (t, &x) in xs.iter().enumerate() {
                let mut fo = map.first_order(x);
                fo.retain(|v| !expected_static.iter().any(|s| (s - v).abs() < 1e-9));
                let mut got = c.first_order[t].clone();
                got.sort_by(f64::total_cmp);
                fo.sort_by(f64::total_cmp);
                assert_eq!(got, fo, "x = {x}");
            }
        }
    }
}

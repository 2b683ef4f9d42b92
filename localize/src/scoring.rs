//! Scoring detected echoes against the simulator's truth: precision and recall.
//!
//! Arrivals closer together than `merge_m` (default 0.25 m: the 400–1200 Hz band resolves
//! c/2B = 0.21 m, and the 50-sample envelope widens each echo further) cannot be told apart,
//! so they are merged into one expected echo whose amplitude is their signed sum and whose
//! kind is that of its strongest member. Expected echoes are those whose |amplitude| is at
//! least `floor` (default 0.1, −20 dB) of the strongest.
//! Detections are matched one to one to expected echoes, nearest first, within `tolerance_m`
//! (default 0.25 m). A detection that matches no expected echo is a false positive, unless it
//! lies within tolerance of a real but weaker echo (above `floor`/5): that one is neither
//! counted for nor against. Recall is over the first- and second-order expected echoes.

use crate::dataset::truth::{Arrival, ArrivalKind};

/// Scoring settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScoreSettings {
    /// Matching tolerance in m (default 0.25).
    pub tolerance_m: f64,
    /// Expected-echo floor relative to the strongest (default 0.1).
    pub floor: f64,
    /// Merge distance in m (default 0.25).
    pub merge_m: f64,
}

impl Default for ScoreSettings {
    fn default() -> Self {
        Self { tolerance_m: 0.25, floor: 0.1, merge_m: 0.25 }
    }
}

/// Counts over one or more recordings.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Score {
    /// Detections matched to an expected echo.
    pub true_positives: usize,
    /// Detections matching nothing real.
    pub false_positives: usize,
    /// Expected first/second-order echoes matched.
    pub recalled: usize,
    /// Expected first/second-order echoes.
    pub expected: usize,
}

impl Score {
    /// TP / (TP + FP) (1 when nothing was detected).
    pub fn precision(&self) -> f64 {
        let d = self.true_positives + self.false_positives;
        if d == 0 { 1.0 } else { self.true_positives as f64 / d as f64 }
    }
    /// Recalled / expected (1 when nothing was expected).
    pub fn recall(&self) -> f64 {
        if self.expected == 0 { 1.0 } else { self.recalled as f64 / self.expected as f64 }
    }
    /// Sum of two scores.
    pub fn add(&mut self, o: Score) {
        self.true_positives += o.true_positives;
        self.false_positives += o.false_positives;
        self.recalled += o.recalled;
        self.expected += o.expected;
    }
}

struct Cluster {
    distance_m: f64,
    amplitude: f64,
    kind: ArrivalKind,
}

fn clusters(arrivals: &[Arrival], merge_m: f64, min_distance_m: f64) -> Vec<Cluster> {
    let mut a: Vec<&Arrival> = arrivals.iter().filter(|a| a.distance_m >= min_distance_m).collect();
    a.sort_by(|x, y| x.distance_m.total_cmp(&y.distance_m));
    let mut out: Vec<(Cluster, f64)> = Vec::new();
    for x in a {
        match out.last_mut() {
            Some((c, strongest)) if x.distance_m - c.distance_m < merge_m => {
                c.amplitude += x.amplitude;
                if x.amplitude.abs() > *strongest {
                    *strongest = x.amplitude.abs();
                    c.kind = x.kind;
                    c.distance_m = x.distance_m;
                }
            }
            _ => out.push((Cluster { distance_m: x.distance_m, amplitude: x.amplitude, kind: x.kind }, x.amplitude.abs())),
        }
    }
    out.into_iter().map(|(c, _)| c).collect()
}

/// Scores one recording's detections against its arrivals, ignoring echoes closer than
/// `min_distance_m` (the front-end's blanking of the direct sound) and beyond `max_distance_m`.
pub fn score(detections: &[f64], arrivals: &[Arrival], s: ScoreSettings, min_distance_m: f64, max_distance_m: f64) -> Score {
    let cl: Vec<Cluster> = clusters(arrivals, s.merge_m, min_distance_m).into_iter().filter(|c| c.distance_m <= max_distance_m).collect();
    let strongest = cl.iter().fold(0.0_f64, |m, c| m.max(c.amplitude.abs()));
    let expected: Vec<&Cluster> = cl.iter().filter(|c| c.amplitude.abs() >= s.floor * strongest).collect();
    let weak: Vec<&Cluster> = cl.iter().filter(|c| c.amplitude.abs() >= 0.2 * s.floor * strongest).collect();
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (i, &d) in detections.iter().enumerate() {
        for (j, e) in expected.iter().enumerate() {
            let gap = (d - e.distance_m).abs();
            if gap <= s.tolerance_m {
                pairs.push((gap, i, j));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut det_used, mut exp_used) = (vec![false; detections.len()], vec![false; expected.len()]);
    for (_, i, j) in pairs {
        if !det_used[i] && !exp_used[j] {
            det_used[i] = true;
            exp_used[j] = true;
        }
    }
    let mut out = Score::default();
    for (i, &d) in detections.iter().enumerate() {
        if det_used[i] {
            out.true_positives += 1;
        } else if !weak.iter().any(|c| (d - c.distance_m).abs() <= s.tolerance_m) {
            out.false_positives += 1;
        }
    }
    for (j, e) in expected.iter().enumerate() {
        if matches!(e.kind, ArrivalKind::FirstOrder | ArrivalKind::LateralEnd | ArrivalKind::SecondOrder) {
            out.expected += 1;
            out.recalled += exp_used[j] as usize;
        }
    }
    out
}

/// Scores a whole survey's echoes against its truth, pose by pose, ignoring distances the
/// front-end `fe` blanks (plus 0.1 m of margin) or does not reach.
pub fn score_dataset(
    truth: &crate::dataset::truth::Truth,
    echoes: &crate::dataset::echoes::Echoes,
    s: ScoreSettings,
    fe: &crate::sensing::FrontEndSettings,
) -> crate::Result<Score> {
    if truth.poses.len() != echoes.recordings.len() {
        return Err(crate::LocalizeError::Input(format!(
            "truth has {} poses but echoes.json has {} recordings",
            truth.poses.len(),
            echoes.recordings.len()
        )));
    }
    let max = fe.max_range_m.unwrap_or(truth.route_length_m + crate::sensing::RANGE_MARGIN_M);
    let mut total = Score::default();
    for (p, r) in truth.poses.iter().zip(&echoes.recordings) {
        total.add(score(&r.distances_m, &p.arrivals, s, fe.blank_m + 0.1, max));
    }
    Ok(total)
}

//! Scoring detected echoes against the simulator's truth: precision and recall.
//!
//! Arrivals closer together than `merge_m` (default 0.25 m: the 400–1200 Hz band resolves
//! c/2B = 0.21 m, and the 50-sample envelope widens each echo further) cannot be told apart,
//! so they are merged into one expected echo whose amplitude is the magnitude of their sum as
//! phasors at `reference_hz` (default 800 Hz, the band's centre): what the band-limited
//! detector sees. A blockage's or joint's two faces, a few centimetres apart, partly cancel
//! (a joint's faces leave about half its near-face echo at 800 Hz) rather than vanish, as a
//! signed sum would make them. Its kind is that of its strongest member. Expected echoes are those whose |amplitude| is at
//! least `floor` (default 0.1, −20 dB) of the strongest.
//! Detections are matched one to one to expected echoes, nearest first, within `tolerance_m`
//! (default 0.25 m). A detection that matches no expected echo is a false positive, unless it
//! lies within tolerance of a real but weaker echo (above `floor`/5): that one is neither
//! counted for nor against. Arrivals (but first-order ones) weaker than the truth's
//! `label_floor`, which truth.json does not list, are scored only as its faint echoes (see
//! [`faint_echoes`]), so that a score is the same from a compact truth as from every arrival. Recall is over the first- and second-order expected echoes (second-order lateral detours
//! included).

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
    /// Frequency at which merged arrivals are summed as phasors, Hz (default 800).
    pub reference_hz: f64,
}

impl Default for ScoreSettings {
    fn default() -> Self {
        Self { tolerance_m: 0.25, floor: 0.1, merge_m: 0.25, reference_hz: 800.0 }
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
    order: u32,
}

/// The arrivals merged within `merge_m` (a chain: each within `merge_m` of the cluster's
/// strongest so far), with the magnitude of their phasor sum at `reference_hz`.
fn clusters<'a>(arrivals: impl Iterator<Item = &'a Arrival>, s: ScoreSettings, min_distance_m: f64) -> Vec<Cluster> {
    let mut a: Vec<&Arrival> = arrivals.filter(|a| a.distance_m >= min_distance_m).collect();
    a.sort_by(|x, y| x.distance_m.total_cmp(&y.distance_m));
    let omega = 2.0 * std::f64::consts::PI * s.reference_hz;
    let phasor = |x: &Arrival| rustfft::num_complex::Complex64::from_polar(x.amplitude, -omega * x.delay_s);
    let mut out: Vec<(Cluster, f64, rustfft::num_complex::Complex64)> = Vec::new();
    for x in a {
        match out.last_mut() {
            Some((c, strongest, sum)) if x.distance_m - c.distance_m < s.merge_m => {
                *sum += phasor(x);
                if x.amplitude.abs() > *strongest {
                    *strongest = x.amplitude.abs();
                    c.kind = x.kind;
                    c.order = x.order;
                    c.distance_m = x.distance_m;
                }
            }
            _ => {
                out.push((Cluster { distance_m: x.distance_m, amplitude: 0.0, kind: x.kind, order: x.order }, x.amplitude.abs(), phasor(x)))
            }
        }
    }
    out.into_iter().map(|(c, _, sum)| Cluster { amplitude: sum.norm(), ..c }).collect()
}

/// Faint echoes: arrivals (but first-order ones) weaker than `label_floor`, which a compact
/// truth does not list, merged as scoring merges arrivals; the distances of those whose merged
/// amplitude is at least [`FAINT_FLOOR`]. Together they can be loud enough to detect (many
/// weak higher orders arriving within a few centimetres), so a detection near one is real:
/// scoring neither counts it for nor against.
pub fn faint_echoes(arrivals: &[Arrival], label_floor: f64, s: ScoreSettings) -> Vec<f64> {
    let faint = arrivals.iter().filter(|a| !a.is_listed(label_floor));
    clusters(faint, s, 0.0).into_iter().filter(|c| c.amplitude >= FAINT_FLOOR).map(|c| c.distance_m).collect()
}

/// Scoring ignores echoes this much beyond the front end's blanking distance, m: a detection at
/// the edge of the blanked direct sound is the direct sound's tail, not an echo.
pub const BLANK_MARGIN_M: f64 = 0.1;

/// Weakest merged amplitude of a faint echo, relative to the direct sound (0.005, −46 dB: a
/// quarter of the weakest echo that excuses a detection near a manhole-dominated pose).
pub const FAINT_FLOOR: f64 = 0.005;

/// Scores one recording's detections against its arrivals, ignoring echoes closer than
/// `min_distance_m` (the front-end's blanking of the direct sound) and beyond `max_distance_m`;
/// `label_floor` is the truth's (no weaker arrival excuses a detection).
pub fn score(
    detections: &[f64],
    arrivals: &[Arrival],
    faint_m: &[f64],
    s: ScoreSettings,
    min_distance_m: f64,
    max_distance_m: f64,
    label_floor: f64,
) -> Score {
    // Exactly what a compact truth lists, so that the score is the same from every arrival.
    let listed = arrivals.iter().filter(|a| a.is_listed(label_floor));
    let cl: Vec<Cluster> = clusters(listed, s, min_distance_m).into_iter().filter(|c| c.distance_m <= max_distance_m).collect();
    let strongest = cl.iter().fold(0.0_f64, |m, c| m.max(c.amplitude.abs()));
    let expected: Vec<&Cluster> = cl.iter().filter(|c| c.amplitude.abs() >= s.floor * strongest).collect();
    let weak_floor = (0.2 * s.floor * strongest).max(label_floor);
    let weak: Vec<&Cluster> = cl.iter().filter(|c| c.amplitude.abs() >= weak_floor).collect();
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
        } else if !weak.iter().any(|c| (d - c.distance_m).abs() <= s.tolerance_m) && !faint_m.iter().any(|f| (d - f).abs() <= s.tolerance_m)
        {
            out.false_positives += 1;
        }
    }
    for (j, e) in expected.iter().enumerate() {
        if matches!(e.kind, ArrivalKind::FirstOrder | ArrivalKind::LateralEnd | ArrivalKind::SecondOrder) || e.order == 2 {
            out.expected += 1;
            out.recalled += exp_used[j] as usize;
        }
    }
    out
}

/// How far a far-end arrival may lie from |x − m| + l of the lateral it belongs to, m: the end
/// corrections of the junction and of the open far end move it by a few centimetres.
const FAR_END_MATCH_M: f64 = 0.2;

/// Per feature of the truth's map, whether the front end heard its lateral's far end: at some
/// pose, a first-order far-end arrival (`LateralEnd`) at |x − m| + l (within 0.2 m) lies within
/// `s.tolerance_m` of a detection. False for features without a lateral. A lateral whose far end
/// was never detected cannot be mapped as one, so the map's lateral recall counts only these.
pub fn far_ends_heard(truth: &crate::dataset::truth::Truth, echoes: &crate::dataset::echoes::Echoes, s: ScoreSettings) -> Vec<bool> {
    let map = &truth.map;
    let mut heard = vec![false; map.positions_m.len()];
    for (p, r) in truth.poses.iter().zip(&echoes.recordings) {
        for a in p.arrivals.iter().filter(|a| a.kind == ArrivalKind::LateralEnd) {
            if !r.distances_m.iter().any(|d| (d - a.distance_m).abs() <= s.tolerance_m) {
                continue;
            }
            for (k, (&m, &l)) in map.positions_m.iter().zip(&map.lateral_lengths_m).enumerate() {
                if l > 0.0 && ((p.x_m - m).abs() + l - a.distance_m).abs() <= FAR_END_MATCH_M {
                    heard[k] = true;
                }
            }
        }
    }
    heard
}

/// Scores a whole survey's echoes against its truth, pose by pose, ignoring distances the
/// front-end `fe` blanks (plus [`BLANK_MARGIN_M`]) or does not reach.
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
        total.add(score(&r.distances_m, &p.arrivals, &p.faint_m, s, fe.blank_m + BLANK_MARGIN_M, max, truth.label_floor));
    }
    Ok(total)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::echoes::{Echoes, RecordingEchoes};
    use crate::dataset::truth::{Truth, TruthPose};
    use crate::measurement_model::PipeMap;

    fn arrival(distance_m: f64, kind: ArrivalKind) -> Arrival {
        Arrival {
            delay_s: 2.0 * distance_m / 343.0,
            distance_m,
            amplitude: 0.2,
            order: 1,
            kind,
            path: Vec::new(),
            is_static: false,
            multiplicity: 1,
        }
    }

    #[test]
    fn a_laterals_far_end_is_heard_when_a_detection_matches_its_arrival() {
        // Laterals of 2 m at 10 and 3 m at 20, seen from x = 4 and x = 6: far ends at
        // 8.06 / 6.06 (with a 6 cm end correction) and 19 / 17. The first is detected at x = 6
        // only (0.1 m off, within the tolerance), the second never (its nearest detection,
        // 18.7 at x = 4, is 0.3 m off); an echo at the second's junction does not count.
        let map = PipeMap::new(vec![0.0, 10.0, 20.0], vec![0.0, 2.0, 3.0]);
        let pose = |x_m: f64, arrivals: Vec<Arrival>| TruthPose { recording: String::new(), x_m, arrivals, faint_m: Vec::new() };
        let truth = Truth {
            route_length_m: 30.0,
            map,
            minor_reflectors_m: Vec::new(),
            poses: vec![
                pose(
                    4.0,
                    vec![
                        arrival(8.06, ArrivalKind::LateralEnd),
                        arrival(19.0, ArrivalKind::LateralEnd),
                        arrival(16.0, ArrivalKind::FirstOrder),
                    ],
                ),
                pose(6.0, vec![arrival(6.06, ArrivalKind::LateralEnd), arrival(17.0, ArrivalKind::LateralEnd)]),
            ],
            seed: 0,
            label_floor: 0.0,
        };
        let rec = |d: Vec<f64>| RecordingEchoes { file: String::new(), amplitudes: vec![1.0; d.len()], distances_m: d };
        let echoes = Echoes { speed_of_sound_mps: 343.0, recordings: vec![rec(vec![16.0, 18.7]), rec(vec![6.16])] };
        assert_eq!(far_ends_heard(&truth, &echoes, ScoreSettings::default()), vec![false, true, false]);
    }
}

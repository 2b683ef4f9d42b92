//! The joint solve: poses and point tracks together, from every echo the association gives.
//!
//! Unknowns are the poses x_0..x_{T−1} and, for every confirmed point track, the virtual point
//! p it shows from each side it was heard from. Each echo assigned to a point track is one
//! factor p − x_t = s·ξ (s = +1 ahead, −1 behind; σz), each odometry step one factor, and the
//! priors fix x₀ (and the end). A reflector the robot crossed has a point on each side, tied by
//! p_behind − p_ahead = w with the width's σ (a blockage echoes from its near face, a manhole
//! with its end correction on each side, so the two differ by a few tenths of a metre). Where
//! other echo paths run on across the crossing they place the robot and w = 0 is only a loose
//! prior; where none does (the old world ended: a manhole's chamber transmits little), the tie
//! alone carries the position across, and its mean matters: w = −2δ, δ the end correction the
//! start reflector showed at pose 0 (`start_end_correction`; a pipe's end correction into a
//! manhole is 0.82 times its radius, and the robot's pipe is the one measure of it the survey
//! gives). Taken as 0 there, every manhole moved the rest of the route on by up to 2δ (two
//! manholes between 150 and 300 mm pipes: 0.37 m). The known start reflector, when heard, has
//! its prior. The problem is linear; it is solved robustly (GNC with
//! a truncated least-squares loss, so that a wrong assignment is dropped rather than bending
//! the trajectory), on the envelope of the normal equations with the variables ordered by
//! position, so time and memory grow linearly with the survey. With the solution, every echo is
//! assigned again — one to one per pose, to the nearest prediction of a point or a static
//! within the gate, a static only within the poses it was heard at — and the graph is solved
//! again.
//!
//! The echo noise is then estimated from the data ([`noise`]: the robust scale of how the
//! echoes of tracks heard at neighbouring poses move against each other, which no fitted
//! position enters), bounded to [σz/4, 4σz] of the survey's nominal σz. The last solve uses
//! σ̂z, so that the marginal σ of every pose (the diagonal of the selected inverse) follows the
//! noise the echoes show.

use super::EchoSlamSettings;
use super::filter::{Hypothesis, KNOWN_START_ID};
use super::tracks::TrackKind;
use crate::pose_graph::gnc::{GncSettings, solve_robust};
use crate::pose_graph::{Edge, PoseGraph, Prior};
use crate::slam::Input;
use std::collections::BTreeMap;

/// One echo assigned to a point track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Pose.
    pub pose: usize,
    /// Echo index in the pose's set.
    pub echo: usize,
    /// +1 when the track lies ahead of the pose, −1 behind.
    pub side: f64,
}

/// A point track after the joint solve.
#[derive(Debug, Clone, PartialEq)]
pub struct SolvedTrack {
    /// Position (the mean of its two sides' points for a crossed reflector), m.
    pub p: f64,
    /// Marginal σ of the position, m.
    pub sigma: f64,
    /// For a crossed reflector, p_behind − p_ahead, m.
    pub width_m: Option<f64>,
    /// The echoes it explains.
    pub observations: Vec<Observation>,
}

/// What the joint solve gives.
#[derive(Debug, Clone, PartialEq)]
pub struct Solved {
    /// Positions, m.
    pub x: Vec<f64>,
    /// Marginal σ of each pose, m.
    pub sigma: Vec<f64>,
    /// Point tracks with at least two echoes.
    pub tracks: Vec<SolvedTrack>,
    /// Static distances with their echoes.
    pub statics: Vec<Static>,
    /// Estimated echo noise σ̂z, m.
    pub sigma_z_m: f64,
    /// Echo factors kept by the robust solve.
    pub used: usize,
    /// Echo factors rejected.
    pub rejected: usize,
    /// Tracks dropped to keep the solve within its cost bound (0 but on pathological echo
    /// sets).
    pub thinned: usize,
}

/// The smallest and largest scale of σ̂z relative to the nominal σz.
const SCALE_BOUNDS: (f64, f64) = (0.25, 4.0);

/// A static echo distance c and the (pose, echo) pairs it explains.
pub type Static = (f64, Vec<(usize, usize)>);

/// One side of a point track: a variable of the joint solve.
#[derive(Debug, Clone, PartialEq)]
struct Side {
    /// The track it belongs to (an index into the tracks).
    track: usize,
    /// +1 ahead, −1 behind.
    side: f64,
    /// Whether the track is the known start reflector.
    known: bool,
    /// Its echoes.
    obs: Vec<Observation>,
}

/// The sides of the confirmed point tracks with two or more echoes in all (the known start
/// reflector with one), and the statics heard at two poses or more.
fn collect(h: &Hypothesis, input: &Input) -> (Vec<Side>, Vec<Static>) {
    let mut points: BTreeMap<u32, Vec<Observation>> = BTreeMap::new();
    let mut statics: BTreeMap<u32, Vec<(usize, usize)>> = BTreeMap::new();
    for (t, a) in h.assignments.iter().enumerate() {
        for s in a.iter().filter(|s| h.confirmed.binary_search(&s.track).is_ok()) {
            match s.kind {
                TrackKind::Point => points.entry(s.track).or_default().push(Observation { pose: t, echo: s.echo, side: s.side }),
                TrackKind::Static => statics.entry(s.track).or_default().push((t, s.echo)),
            }
        }
    }
    let statics = statics
        .into_values()
        .filter(|o| o.len() >= 2)
        .map(|o| (o.iter().map(|&(t, i)| input.echoes[t][i]).sum::<f64>() / o.len() as f64, o))
        .collect();
    let mut sides = Vec::new();
    for (k, (id, obs)) in points.into_iter().filter(|(id, o)| o.len() >= 2 || (*id == KNOWN_START_ID && !o.is_empty())).enumerate() {
        for side in [1.0, -1.0] {
            let o: Vec<Observation> = obs.iter().copied().filter(|b| b.side == side).collect();
            if !o.is_empty() {
                sides.push(Side { track: k, side, known: id == KNOWN_START_ID, obs: o });
            }
        }
    }
    (sides, statics)
}

/// Initial positions of the sides from the poses.
fn positions(sides: &[Side], x: &[f64], input: &Input) -> Vec<f64> {
    sides
        .iter()
        .map(|s| s.obs.iter().map(|b| x[b.pose] + b.side * input.echoes[b.pose][b.echo]).sum::<f64>() / s.obs.len() as f64)
        .collect()
}

/// The joint graph of poses and sides with echo noise `sigma_z`.
fn graph(input: &Input, sides: &[Side], x: &[f64], p: &[f64], sigma_z: f64, s: &EchoSlamSettings) -> PoseGraph {
    let n = input.echoes.len();
    let mut g = input.base_graph();
    g.n = n + sides.len();
    g.order_by = Some(x.iter().chain(p).copied().collect());
    let end_correction = start_end_correction(input, sides);
    let spans: Vec<(usize, usize)> = sides.iter().map(|side| pose_span(&side.obs)).collect();
    for (k, side) in sides.iter().enumerate() {
        if let (true, Some(start)) = (side.known, input.start_reflector_m) {
            g.priors.push(Prior { t: n + k, value: start, sigma: s.start_reflector_sigma_m });
        }
        // The two sides of a crossed reflector: the ahead side is listed first.
        if k > 0 && sides[k - 1].track == side.track {
            let width = if crossed_opaquely(&spans, k - 1, k) { -2.0 * end_correction } else { 0.0 };
            g.fixed.push(Edge { i: n + k - 1, j: n + k, value: width, sigma: s.reflector_width_sigma_m });
        }
        for b in &side.obs {
            g.robust.push(Edge { i: b.pose, j: n + k, value: b.side * input.echoes[b.pose][b.echo], sigma: sigma_z });
        }
    }
    g
}

/// The first and last pose of a side's echoes.
fn pose_span(obs: &[Observation]) -> (usize, usize) {
    obs.iter().fold((usize::MAX, 0), |(lo, hi), b| (lo.min(b.pose), hi.max(b.pose)))
}

/// Whether the robot crossed the reflector of sides `ahead` and `behind` (one track's, by
/// their pose `spans`) with no other echo path heard on both sides of the crossing: the old
/// world ended there, as behind a manhole's chamber, which transmits little.
fn crossed_opaquely(spans: &[(usize, usize)], ahead: usize, behind: usize) -> bool {
    let (last_ahead, first_behind) = (spans[ahead].1, spans[behind].0);
    !spans.iter().enumerate().any(|(k, &(lo, hi))| k != ahead && k != behind && lo <= last_ahead && hi >= first_behind)
}

/// The end correction the start reflector shows: at pose 0, where the robot's distance from
/// it is known, its echo less that distance, m (0 when it was not heard there; never
/// negative). A closed end shows none, a manhole 0.82 times the pipe's radius.
fn start_end_correction(input: &Input, sides: &[Side]) -> f64 {
    let (Some(start), Some(side)) = (input.start_reflector_m, sides.iter().find(|side| side.known)) else {
        return 0.0;
    };
    let excess: Vec<f64> =
        side.obs.iter().filter(|b| b.pose == 0).map(|b| input.echoes[0][b.echo] - (input.start_m - start).abs()).collect();
    if excess.is_empty() {
        return 0.0;
    }
    (excess.iter().sum::<f64>() / excess.len() as f64).max(0.0)
}

/// Most factorisation cost per variable (Σᵢ wᵢ² / n over the envelope's row widths): a mean
/// row of 512 variables. A survey's rows hold the poses and reflectors within sensing range
/// of a pose (a few hundred at most, in the shipped layouts and the benchmark far fewer), so
/// the bound binds only on pathological echo sets: a robot standing still for hundreds of
/// recordings, or clutter confirmed as hundreds of reflectors that every pose hears. There
/// the cost would grow with the square of the survey's length.
const MAX_COST_PER_VARIABLE: u64 = 1 << 18;

/// The joint graph, with the tracks of fewest echoes dropped (a tenth at a time; their echoes
/// stay unexplained) until its factorisation fits [`MAX_COST_PER_VARIABLE`], so that the solve
/// stays linear in the survey's length whatever the echoes (`max_cost_per_variable` is
/// [`MAX_COST_PER_VARIABLE`] but in tests). Counts the dropped tracks.
#[allow(clippy::too_many_arguments)]
fn within_budget(
    input: &Input,
    sides: &mut Vec<Side>,
    x: &[f64],
    p: &mut Vec<f64>,
    sigma_z: f64,
    s: &EchoSlamSettings,
    max_cost_per_variable: u64,
    thinned: &mut usize,
) -> PoseGraph {
    loop {
        let g = graph(input, sides, x, p, sigma_z, s);
        if g.factorisation_cost() <= max_cost_per_variable.saturating_mul(g.n as u64) {
            return g;
        }
        let mut echoes: BTreeMap<usize, usize> = BTreeMap::new();
        for side in sides.iter().filter(|side| !side.known) {
            *echoes.entry(side.track).or_default() += side.obs.len();
        }
        if echoes.is_empty() {
            return g;
        }
        let mut weakest: Vec<(usize, usize)> = echoes.into_iter().map(|(t, n)| (n, t)).collect();
        weakest.sort_unstable();
        let drop: std::collections::BTreeSet<usize> = weakest.iter().take(weakest.len().div_ceil(10)).map(|&(_, t)| t).collect();
        *thinned += drop.len();
        let keep: Vec<bool> = sides.iter().map(|side| !drop.contains(&side.track)).collect();
        *p = p.iter().zip(&keep).filter(|(_, k)| **k).map(|(v, _)| *v).collect();
        let mut k = keep.iter();
        sides.retain(|_| *k.next().unwrap_or(&true));
    }
}

/// Assigns every echo again, one to one per pose, to the side or static whose prediction is
/// nearest within `gate`·σ. A side predicts only from its own side of the robot, at every
/// pose (so a track the pass lost for a while takes its echoes back); a static only between
/// the first and the last pose it was heard at: it exists only while the robot lies between
/// the two reflectors that make it, and its distance does not change, so elsewhere it would
/// take whatever echo lies near it — with echoes a metre apart, one at most poses of the
/// survey.
fn reassociate(
    input: &Input,
    x: &[f64],
    sides: &[Side],
    p: &[f64],
    statics: &[Static],
    sigma_z: f64,
    gate: f64,
) -> (Vec<Side>, Vec<Static>) {
    let mut out: Vec<Side> = sides.iter().map(|s| Side { obs: Vec::new(), ..s.clone() }).collect();
    let mut stat: Vec<Static> = statics.iter().map(|(c, _)| (*c, Vec::new())).collect();
    let n_sides = sides.len();
    // Per pose, the statics heard at it or at poses on both sides of it (a static's echoes
    // are in pose order): a static takes echoes there only (none when it was never heard).
    let mut heard_at: Vec<Vec<usize>> = vec![Vec::new(); input.echoes.len()];
    for (j, (_, heard)) in statics.iter().enumerate() {
        if let (Some(a), Some(b)) = (heard.first(), heard.last()) {
            for poses in &mut heard_at[a.0..=b.0] {
                poses.push(j);
            }
        }
    }
    // The sides by position, so that each pose looks only at those within reach of its echoes.
    let mut by_position: Vec<usize> = (0..n_sides).collect();
    by_position.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let sorted_p: Vec<f64> = by_position.iter().map(|&k| p[k]).collect();
    for (t, z) in input.echoes.iter().enumerate() {
        let Some(&farthest) = z.last() else { continue };
        let reach = farthest + gate * sigma_z;
        let near = sorted_p.partition_point(|&v| v < x[t] - reach)..sorted_p.partition_point(|&v| v <= x[t] + reach);
        // (|residual|, side or static, echo)
        let mut cands: Vec<(f64, usize, usize)> = Vec::new();
        let near_sides = by_position[near].iter().map(|&k| (k, sides[k].side * (p[k] - x[t])));
        let heard_statics = heard_at[t].iter().map(|&j| (n_sides + j, stat[j].0));
        for (k, mu) in near_sides.chain(heard_statics) {
            if mu <= 0.0 {
                continue;
            }
            let lo = z.partition_point(|&d| d < mu - gate * sigma_z);
            for (i, &d) in z.iter().enumerate().skip(lo) {
                if d > mu + gate * sigma_z {
                    break;
                }
                cands.push(((d - mu).abs(), k, i));
            }
        }
        cands.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        let mut used_echo = vec![false; z.len()];
        let mut used = vec![false; n_sides + stat.len()];
        for (_, k, i) in cands {
            if used_echo[i] || used[k] {
                continue;
            }
            used_echo[i] = true;
            used[k] = true;
            if k < n_sides {
                out[k].obs.push(Observation { pose: t, echo: i, side: sides[k].side });
            } else {
                stat[k - n_sides].1.push((t, i));
            }
        }
    }
    (out, stat)
}

/// The echo noise σ the association shows, from differences that no fitted position enters.
/// A point track heard from the same side at poses t and t + 1 moves its echo by s·(ξ' − ξ) =
/// −(x_{t+1} − x_t) plus the difference of two echo noises (variance 2σ²); the k ≥ 3 tracks
/// heard at the same pair of poses share the motion, so each one's move less their median
/// is noise of variance about 2σ²(1 − 1/k) (exact for the mean; the median, robust to a wrong
/// association, is near it). A static heard at t and t + 1 gives ξ' − ξ, variance 2σ². Each
/// scaled to one echo, their robust scale (1.4826 × the median absolute value: a wrong
/// association is an outlier, not a wider Gaussian) is σ.
///
/// Residuals about the solved positions would not do: the positions are fitted to echoes the
/// association chose for being near their predictions, and with echoes a metre apart or
/// closer the fit and the choice tighten each other, round after round, to a fraction of the
/// true noise (a measured quarter on a 75 m range). Returns `sigma_z` with fewer than ten
/// differences.
fn noise(input: &Input, sides: &[Side], statics: &[Static], sigma_z: f64) -> f64 {
    let mut moves: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
    for side in sides {
        for w in side.obs.windows(2) {
            let (a, b) = (w[0], w[1]);
            if b.pose == a.pose + 1 && a.side == b.side {
                let v = a.side * (input.echoes[b.pose][b.echo] - input.echoes[a.pose][a.echo]);
                moves.entry(a.pose).or_default().push(v);
            }
        }
    }
    let mut unit: Vec<f64> = Vec::new();
    for v in moves.values_mut().filter(|v| v.len() >= 3) {
        let k = v.len() as f64;
        let mid = v.len() / 2;
        let median = *v.select_nth_unstable_by(mid, f64::total_cmp).1;
        let scale = (k / (k - 1.0)).sqrt() / std::f64::consts::SQRT_2;
        unit.extend(v.iter().map(|m| (m - median).abs() * scale));
    }
    for (_, heard) in statics {
        for w in heard.windows(2) {
            let ((t0, e0), (t1, e1)) = (w[0], w[1]);
            if t1 == t0 + 1 {
                unit.push((input.echoes[t1][e1] - input.echoes[t0][e0]).abs() / std::f64::consts::SQRT_2);
            }
        }
    }
    if unit.len() < 10 {
        return sigma_z;
    }
    let mid = unit.len() / 2;
    let (_, median, _) = unit.select_nth_unstable_by(mid, f64::total_cmp);
    1.4826 * *median
}

/// The robust solve's settings: its truncation at the association gate, so that an echo the
/// gate would not assign is the one the loss drops. [`solve`] and [`end_evidence`] share them.
fn robust(s: &EchoSlamSettings) -> GncSettings {
    GncSettings { threshold: s.gate_sigmas, ..GncSettings::default() }
}

/// Solves a hypothesis jointly (see the module docs), starting from echo noise `sigma_z`;
/// None if the graph is singular.
pub fn solve(input: &Input, h: &Hypothesis, sigma_z: f64, s: &EchoSlamSettings) -> Option<Solved> {
    let n = input.echoes.len();
    let gnc = robust(s);
    let (mut sides, mut statics) = collect(h, input);
    let mut x = h.x.clone();
    let mut p = positions(&sides, &x, input);
    let mut weights: Vec<f64> = Vec::new();
    let mut thinned = 0;
    for round in 0..=s.reassociation_rounds {
        if round > 0 {
            (sides, statics) = reassociate(input, &x, &sides, &p, &statics, sigma_z, s.gate_sigmas);
            // A side that lost its echoes to others is dropped (a track keeps one at least).
            let keep: Vec<bool> = sides.iter().map(|side| !side.obs.is_empty()).collect();
            p = p.iter().zip(&keep).filter(|(_, k)| **k).map(|(v, _)| *v).collect();
            sides.retain(|side| !side.obs.is_empty());
        }
        let g = within_budget(input, &mut sides, &x, &mut p, sigma_z, s, MAX_COST_PER_VARIABLE, &mut thinned);
        let sol = solve_robust(&g, gnc, false)?;
        x = sol.solution.x[..n].to_vec();
        p = sol.solution.x[n..].to_vec();
        weights = sol.weights;
    }
    // The echo noise the solution shows, then the final solve with it.
    let sigma_z = noise(input, &sides, &statics, sigma_z).clamp(input.sigma_z_m * SCALE_BOUNDS.0, input.sigma_z_m * SCALE_BOUNDS.1);
    let g = graph(input, &sides, &x, &p, sigma_z, s);
    let sol = g.solve(&weights, true)?;
    let rejected = weights.iter().filter(|&&w| w == 0.0).count();
    // Factors were pushed side by side, observation by observation: edge e is the e-th.
    let mut e = 0;
    let mut tracks: Vec<SolvedTrack> = Vec::new();
    let mut last_track = usize::MAX;
    for (k, side) in sides.into_iter().enumerate() {
        let kept: Vec<Observation> = side
            .obs
            .into_iter()
            .filter(|_| {
                e += 1;
                weights[e - 1] > 0.0
            })
            .collect();
        let (v, sd) = (sol.x[n + k], sol.sigma[n + k]);
        if side.track == last_track
            && let Some(t) = tracks.last_mut()
        {
            // The behind side of a crossed reflector.
            t.width_m = Some(v - t.p);
            t.p = 0.5 * (t.p + v);
            t.sigma = 0.5 * (t.sigma.hypot(sd));
            t.observations.extend(kept);
        } else {
            tracks.push(SolvedTrack { p: v, sigma: sd, width_m: None, observations: kept });
        }
        last_track = side.track;
    }
    tracks.retain(|t| !t.observations.is_empty());
    Some(Solved {
        x: sol.x[..n].to_vec(),
        sigma: sol.sigma[..n].to_vec(),
        tracks,
        statics,
        sigma_z_m: sigma_z,
        used: weights.len() - rejected,
        rejected,
        thinned,
    })
}

/// The log-likelihood of the known end given a hypothesis's association, nats: the joint
/// solve of its poses and tracks from the start alone predicts the last pose as N(x̂, σ²)
/// (the problem is linear, so over the echoes the robust solve keeps this is the exact
/// conditional), and the end is scored by that density, its normalisation (−ln σ)
/// included. A forward pass cannot weigh the end itself: its tracks are placed in the
/// lineage's own frame, which drifts with the odometry, so forcing the last pose onto the end
/// misplaces every echo there and penalises a right association for the drift the joint
/// solve removes. `None` without a known end or when the graph is singular.
pub fn end_evidence(input: &Input, h: &Hypothesis, sigma_z: f64, s: &EchoSlamSettings) -> Option<f64> {
    let end = input.end_m?;
    let open = Input { end_m: None, ..input.clone() };
    let n = open.echoes.len();
    let (mut sides, _) = collect(h, &open);
    let mut p = positions(&sides, &h.x, &open);
    let mut thinned = 0;
    let g = within_budget(&open, &mut sides, &h.x, &mut p, sigma_z, s, MAX_COST_PER_VARIABLE, &mut thinned);
    let sol = solve_robust(&g, robust(s), true)?;
    let (mean, sigma) = (sol.solution.x[n - 1], sol.solution.sigma[n - 1].hypot(crate::slam::PRIOR_SIGMA_M));
    let z = (end - mean) / sigma;
    Some(-0.5 * z * z - sigma.ln() - 0.5 * (2.0 * std::f64::consts::PI).ln())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slam::echo_slam::filter::Assignment;

    /// A survey of `n` poses 2 m apart from 0.5 m whose odometry over-reads every step by
    /// `bias` m, hearing a reflector at 30 m ahead at every pose (noise-free), the end known
    /// at its true position; with `heard` false no echo is assigned.
    fn drifting(n: usize, bias: f64, heard: bool) -> (Input, Hypothesis) {
        let x: Vec<f64> = (0..n).map(|t| 0.5 + 2.0 * t as f64).collect();
        let echoes: Vec<Vec<f64>> = x.iter().map(|v| vec![30.0 - v]).collect();
        let odometry = vec![2.0 + bias; n - 1];
        let input = Input::without_amplitudes(echoes, odometry.clone(), 0.02, 0.5, 0.5, Some(x[n - 1]), 75.0);
        let assignments = (0..n)
            .map(|_| if heard { vec![Assignment { echo: 0, track: 1, kind: TrackKind::Point, side: 1.0 }] } else { Vec::new() })
            .collect();
        let dead_reckoned = std::iter::once(0.5).chain(odometry.iter().scan(0.5, |p, u| {
            *p += u;
            Some(*p)
        }));
        (input, Hypothesis { x: dead_reckoned.collect(), assignments, confirmed: vec![1], score: 0.0 })
    }

    #[test]
    fn with_no_echo_the_end_is_scored_by_dead_reckoning() {
        // No association: the last pose is x0 + Σu with variance (T − 1)σu², and the end's
        // evidence is that Gaussian's log-density at the end.
        let (input, h) = drifting(6, 0.1, false);
        let s = EchoSlamSettings::default();
        let got = end_evidence(&input, &h, 0.02, &s).expect("solvable");
        let (mean, sigma) = (0.5 + 5.0 * 2.1, 0.5 * 5f64.sqrt());
        let z = (10.5 - mean) / sigma;
        let want = -0.5 * z * z - sigma.ln() - 0.5 * (2.0 * std::f64::consts::PI).ln();
        assert!((got - want).abs() < 1e-6, "{got} against {want}");
    }

    #[test]
    fn the_echoes_not_the_drifting_odometry_place_the_end() {
        // The odometry over-reads by 0.2 m a step (1 m at the end); the reflector's echoes
        // give each step exactly. Their joint solve predicts the true end within a few σz,
        // so the true end is far likelier under the association than under dead reckoning,
        // and than an end where the odometry puts it.
        let (input, heard) = drifting(6, 0.2, true);
        let (_, deaf) = drifting(6, 0.2, false);
        let s = EchoSlamSettings::default();
        let with_echoes = end_evidence(&input, &heard, 0.02, &s).expect("solvable");
        let without = end_evidence(&input, &deaf, 0.02, &s).expect("solvable");
        assert!(with_echoes > without + 2.0, "{with_echoes} against {without}");
        let odometry_end = Input { end_m: Some(10.5 + 1.0), ..input.clone() };
        let at_odometry = end_evidence(&odometry_end, &heard, 0.02, &s).expect("solvable");
        assert!(with_echoes > at_odometry + 100.0, "{with_echoes} against {at_odometry}");
        // No end, no evidence.
        assert_eq!(end_evidence(&Input { end_m: None, ..input }, &heard, 0.02, &s), None);
    }

    /// A robot standing still for 100 recordings, hearing 30 reflectors, the k-th from the
    /// first 3(k + 1) poses: every reflector row spans the poses, so the cost grows with the
    /// square of the survey. Under a bound a quarter of the cost, the weakest tracks go first
    /// and the graph then fits; without a bound nothing goes.
    #[test]
    fn the_weakest_tracks_are_dropped_until_the_solve_fits_its_bound() {
        let poses = 100;
        let echoes: Vec<Vec<f64>> = (0..poses).map(|_| (0..30).map(|k| 1.0 + 2.0 * k as f64).collect()).collect();
        let input = Input::without_amplitudes(echoes, vec![0.0; poses - 1], 0.1, 0.5, 0.5, None, 75.0);
        let sides: Vec<Side> = (0..30)
            .map(|k| Side {
                track: k,
                side: 1.0,
                known: false,
                obs: (0..3 * (k + 1)).map(|t| Observation { pose: t, echo: k, side: 1.0 }).collect(),
            })
            .collect();
        let x = vec![0.5; poses];
        let s = EchoSlamSettings::default();
        let (mut kept, mut p) = (sides.clone(), positions(&sides, &x, &input));
        let full = graph(&input, &kept, &x, &p, 0.1, &s);
        let bound = full.factorisation_cost() / full.n as u64 / 4;
        let mut thinned = 0;
        let g = within_budget(&input, &mut kept, &x, &mut p, 0.1, &s, bound, &mut thinned);
        assert!(g.factorisation_cost() <= bound * g.n as u64);
        assert!(thinned > 0 && thinned == 30 - kept.len() && p.len() == kept.len());
        let weakest_kept = kept.iter().map(|side| side.obs.len()).min().unwrap();
        assert!(sides.iter().filter(|side| !kept.iter().any(|k| k.track == side.track)).all(|d| d.obs.len() <= weakest_kept));
        assert!(g.solve(&vec![1.0; g.robust.len()], true).is_some());
        let (mut all, mut p_all, mut none) = (sides.clone(), positions(&sides, &x, &input), 0);
        within_budget(&input, &mut all, &x, &mut p_all, 0.1, &s, u64::MAX, &mut none);
        assert_eq!((all.len(), none), (30, 0));
    }

    /// A survey that moves the robot 0.5 m per pose past 12 reflectors ahead, heard with noise
    /// N(0, σ²), among clutter a metre apart, and one static at 7.3 m heard at poses 10–39;
    /// with the sides and the static associated as the pass would.
    fn noisy(sigma: f64, seed: u64) -> (Input, Vec<Side>, Vec<Static>) {
        use rand::{RngExt, SeedableRng};
        use rand_distr::{Distribution, Normal};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let z = Normal::new(0.0, sigma).expect("valid σ");
        let poses = 60;
        let (mut echoes, mut sides, mut statics) = (Vec::new(), Vec::new(), vec![(7.3, Vec::new())]);
        for k in 0..12 {
            sides.push(Side { track: k, side: 1.0, known: false, obs: Vec::new() });
        }
        for t in 0..poses {
            let x = 0.5 * t as f64;
            let mut e: Vec<f64> = (0..40).map(|_| rng.random::<f64>() * 40.0).collect();
            for (k, side) in sides.iter_mut().enumerate() {
                side.obs.push(Observation { pose: t, echo: e.len(), side: 1.0 });
                e.push(40.0 + 3.0 * k as f64 - x + z.sample(&mut rng));
            }
            if (10..40).contains(&t) {
                statics[0].1.push((t, e.len()));
                e.push(7.3 + z.sample(&mut rng));
            }
            echoes.push(e);
        }
        let input = Input::without_amplitudes(echoes, vec![0.5; poses - 1], 0.1, 0.5, 0.0, None, 80.0);
        (input, sides, statics)
    }

    #[test]
    fn the_echo_noise_is_what_the_associated_echoes_show() {
        for (sigma, seed) in [(0.02, 1), (0.1, 2), (0.3, 3)] {
            let (input, sides, statics) = noisy(sigma, seed);
            // Whatever the nominal σ, and with no positions at all.
            for nominal in [0.05, 0.5] {
                let est = noise(&input, &sides, &statics, nominal);
                assert!((est / sigma - 1.0).abs() < 0.1, "σ {sigma}: estimated {est}");
            }
        }
        // A sixth of the associations wrong (echoes of clutter, tens of metres off): within
        // 25 % (the standard deviation would be metres).
        let (input, mut sides, statics) = noisy(0.1, 4);
        for side in sides.iter_mut().step_by(6) {
            for o in &mut side.obs {
                o.echo = (o.pose * 7 + side.track) % 40;
            }
        }
        let est = noise(&input, &sides, &statics, 0.1);
        assert!((est / 0.1 - 1.0).abs() < 0.25, "estimated {est}");
        // Too little to tell: the nominal σ.
        assert_eq!(noise(&input, &[], &[], 0.07), 0.07);
    }

    #[test]
    fn a_static_takes_echoes_only_where_it_was_heard() {
        let (mut input, sides, statics) = noisy(0.05, 5);
        // An echo at the static's distance at pose 50, outside its span (poses 10–39).
        input.echoes[50].push(7.3);
        for z in &mut input.echoes {
            z.sort_by(f64::total_cmp);
        }
        let x: Vec<f64> = (0..input.echoes.len()).map(|t| 0.5 * t as f64).collect();
        let p: Vec<f64> = (0..sides.len()).map(|k| 40.0 + 3.0 * k as f64).collect();
        let (_, stat) = reassociate(&input, &x, &sides, &p, &statics, 0.05, 3.0);
        let poses: Vec<usize> = stat[0].1.iter().map(|h| h.0).collect();
        assert!(poses.iter().all(|t| (10..40).contains(t)), "{poses:?}");
        assert!(poses.len() >= 25, "{}", poses.len());
    }
}

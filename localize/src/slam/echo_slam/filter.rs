//! The sequential pass: pose by pose, a beam of hypotheses, each a trajectory so far with its
//! tracks and its echo-to-track association, scored by a likelihood ratio against clutter.
//!
//! For a hypothesis at x_{t−1} and the odometry u_t, the new pose's score over candidate
//! positions x is
//!
//! S(x) = −(x − x_{t−1} − u_t)²/(2σu²) + Σ_k ln(1 − q_k + q_k·N(ξ*; μ_k(x), σ_k²)/λ),
//!
//! the odometry prior times, for every track k predicted in range, the chance that it is
//! heard (q_k = existence × detection rate) at the echo ξ* nearest its prediction μ_k(x), or
//! missed; λ is the density per metre of the echoes no track explains, clutter and births
//! (every echo of the pose in the first pass, then what the first solution shows; see
//! `echo_slam::new_echo_density`). Each hit's
//! likelihood ratio also includes its amplitude's (`amplitude_gain`), and q of a confirmed
//! track falls with its misses (its existence, [`Track::miss`]). S is evaluated on a
//! grid of σz/2 over the odometry window (its terms are Gaussian bumps around
//! x = p_k ∓ ξ_i, so the cost is that of the bumps, not of grid × tracks). Each local maximum
//! within `mode_drop` of the best becomes a child hypothesis: at its position the echoes are
//! assigned to tracks one to one (greedily by likelihood gain; each echo explained at most
//! once, the rest by clutter or a birth), the position is refined by least squares on the
//! assigned echoes and the odometry, and the child's score adds the step's log-likelihood
//! ratio. The best `beam` children, at least σz/2 apart and within `beam_drop_nats` of the
//! best child, carry on. Competing alignments — the ghost shift a lateral invites, a periodic run of
//! joints — are thus kept until later poses decide between them, and no longer: a lineage
//! shifted rigidly from the truth is as likely as the truth at every pose but the first few
//! (echoes fix positions only relative to the map they build), and two lineages of one
//! trajectory differ by several nats a pose through their births and confirmations alone
//! (measured on the localize bench's long route: ±10 nats a pose between the true lineage and
//! one 1.6 m off). A lineage left in the beam hundreds of nats behind is therefore not
//! improbable but waiting: on that route one 1.6 m off, 190 nats behind after 100 poses,
//! drifted ahead of the true one by pose 200, and kept the whole survey 1.6 m off. The bound
//! is where a competitor stops widening σ (see [`EchoSlamSettings::beam_drop_nats`]); a
//! tighter one (12 nats) also drops the true lineage where one lateral's ghost shift leads it
//! for a while (the long_pipe layout from recordings).
//!
//! Crossing a reflector changes which points exist: beyond it, the detour copies a lateral
//! adds vanish, and a lateral's far end jumps to the other side ([`Track::mirror`]). The
//! points beyond a crossed reflector may therefore retire unheard at no cost, and each that
//! was heard at the last pose leaves a mirror, which takes its echo at once (see [`mirrors`]).
//! A crossed manhole, nearly opaque, replaces the whole acoustic world instead: a crossing is
//! scored as a mixture over the reflector being opaque or transparent ([`opacity_mixture`]).

use super::EchoSlamSettings;
use super::detection::Detection;
use super::tracks::{Track, TrackKind};
use crate::slam::Input;
use rayon::prelude::*;

/// One echo assigned to a track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Assignment {
    /// Index of the echo in its pose's set.
    pub echo: usize,
    /// The track's id.
    pub track: u32,
    /// The track's kind.
    pub kind: TrackKind,
    /// +1 when the (point) track lay ahead of the pose, −1 behind; 0 for a static.
    pub side: f64,
}

/// A surviving hypothesis at the end of the pass.
#[derive(Debug, Clone, PartialEq)]
pub struct Hypothesis {
    /// Positions, m.
    pub x: Vec<f64>,
    /// Per pose, the echoes assigned to tracks, births included (a born echo is assigned to
    /// each of its three interpretations).
    pub assignments: Vec<Vec<Assignment>>,
    /// The tracks this lineage confirmed.
    pub confirmed: Vec<u32>,
    /// Log-likelihood ratio against all-clutter, nats.
    pub score: f64,
}

/// A node of the hypothesis tree: one pose of one lineage.
struct Node {
    parent: Option<usize>,
    x: f64,
    assignments: Vec<Assignment>,
    confirmed: Vec<u32>,
}

/// A hypothesis in the beam.
#[derive(Clone)]
struct Live {
    node: usize,
    x: f64,
    tracks: Vec<Track>,
    score: f64,
}

/// What a step makes of one hypothesis at one candidate position.
struct Step {
    x: f64,
    assignments: Vec<Assignment>,
    /// The reflector the step crossed, if any ([`crossed`]).
    crossing: Option<Crossing>,
    /// Whether the crossed reflector is taken as opaque ([`opaque`]).
    opaque: bool,
    /// The mirrors the step's crossing creates ([`mirrors`]).
    mirrors: Vec<MirrorBirth>,
    score: f64,
}

/// A mirror a step creates: of track `far` in the crossed reflector `near` (indices in the
/// hypothesis' tracks), heard at once at echo `echo` when its likelihood ratio there beats a
/// miss.
#[derive(Debug, Clone, Copy)]
struct MirrorBirth {
    far: usize,
    near: usize,
    echo: Option<usize>,
}

/// The pose's echoes and what scoring them needs.
struct Echoes<'a> {
    d: &'a [f64],
    a: &'a [f64],
    /// Per echo, ln p_c(ln a): the log-density of its log-amplitude among all the survey's
    /// echoes (empty when the echoes carry no amplitudes).
    ln_clutter_amplitude: &'a [f64],
    /// Clutter density, echoes per metre.
    lambda: f64,
    /// Echo-distance noise σz, m.
    sigma_z: f64,
    /// The survey's detection curve, once a solution has shown it.
    detection: Option<Detection>,
}

/// Per-track quantities of one step at the pose's predicted position.
struct Pred {
    q: f64,
    sigma: f64,
    /// ln(1 − q): the log-probability of a miss.
    ln_miss: f64,
}

impl Pred {
    /// ln(q/(√(2π)·σ·λ)): the log-likelihood ratio of an echo exactly at the prediction
    /// against clutter, with σ floored at `sigma_floor`.
    fn ln_peak(&self, sigma_floor: f64, lambda: f64) -> f64 {
        (self.q / ((2.0 * std::f64::consts::PI).sqrt() * self.sigma.max(sigma_floor) * lambda)).ln()
    }
}

/// The id of the reflector known at the start.
pub const KNOWN_START_ID: u32 = 0;

/// Echoes nearer than this are the direct sound, blanked by the front end, m.
pub const BLANK_M: f64 = 0.4;

/// A track's chance of being heard when predicted in range: its prior existence
/// ([`Track::prior_existence`]) times its detection probability, which depends on the track's
/// amplitude through the survey's curve, not on the track's own hits (estimated from those, it
/// would reward a hypothesis for retiring the tracks that miss).
fn pred(t: &Track, x: f64, s: &EchoSlamSettings, e: &Echoes) -> Pred {
    let q = t.prior_existence(s.track_survival) * detection(t, e.detection, s);
    Pred { q, sigma: (e.sigma_z * e.sigma_z + t.variance_from(x, s.reflector_width_sigma_m)).sqrt(), ln_miss: (1.0 - q).ln() }
}

/// The chance that track `t`, if its path still exists, is heard: the survey's detection curve
/// at the track's amplitude once one is fitted and the amplitude known, else the prior constant.
fn detection(t: &Track, curve: Option<Detection>, s: &EchoSlamSettings) -> f64 {
    match curve {
        Some(c) if t.amplitude_samples > 0 => c.probability(t.log_amplitude),
        _ => s.detection_probability,
    }
}

/// The odometry prior's log-density at `x`, up to a constant: N(x; x_pred, σ²).
fn odometry_prior(x: f64, x_pred: f64, sigma: f64) -> f64 {
    -(x - x_pred).powi(2) / (2.0 * sigma * sigma)
}

/// Whether an echo predicted at `mu` could be reported: beyond the blanked zone and within
/// the sensing range.
pub(super) fn in_range(mu: f64, range_m: f64) -> bool {
    mu > BLANK_M && mu <= range_m
}

/// Indices of the sorted `d` within [lo, hi].
fn within(d: &[f64], lo: f64, hi: f64) -> std::ops::Range<usize> {
    let a = d.partition_point(|&v| v < lo);
    let b = d.partition_point(|&v| v <= hi);
    a..b.max(a)
}

/// The log-likelihood ratio of echo `i`'s amplitude under track `t` heard from `x` against
/// clutter's. A reflector's echo keeps its amplitude from pose to pose (plane waves do not
/// spread; the path's reflection and transmission coefficients stay until the robot crosses a
/// feature), while the echoes of a pose range over two orders of magnitude. So the track
/// predicts ln a ~ N(ℓ̄, σa²(1 + 1/n)) from the mean ℓ̄ of its n echoes, mixed with the clutter
/// density p_c (weight `amplitude_outlier`: interfering arrivals can add or cancel), and the
/// ratio is ln[(1 − w)·N + w·p_c] − ln p_c ≥ ln w. Zero when the amplitude to expect is
/// unknown: no echoes yet, a point about to be heard from its other side, or none heard since
/// the robot crossed a reflector (the crossed reflector's transmission then enters or leaves
/// every echo path that runs through it, a junction's (2/3)² = 0.44 on a round trip; see
/// [`advance`]).
fn amplitude_gain(t: &Track, x: f64, e: &Echoes, i: usize, s: &EchoSlamSettings) -> f64 {
    if e.ln_clutter_amplitude.is_empty() || t.amplitude_samples == 0 || (t.kind == TrackKind::Point && t.predict(x).1 != t.side_heard) {
        return 0.0;
    }
    let var = s.amplitude_sigma * s.amplitude_sigma * (1.0 + 1.0 / t.amplitude_samples as f64);
    let z2 = (e.a[i].max(1e-6).ln() - t.log_amplitude).powi(2) / var;
    let track = (-0.5 * z2).exp() / (2.0 * std::f64::consts::PI * var).sqrt();
    let clutter = e.ln_clutter_amplitude[i].exp();
    ((1.0 - s.amplitude_outlier) * track + s.amplitude_outlier * clutter).ln() - e.ln_clutter_amplitude[i]
}

/// Per pose and echo, ln p_c(ln a) (see [`Echoes::ln_clutter_amplitude`]): a histogram of the
/// survey's log-amplitudes in bins of `AMPLITUDE_BIN` nats, smoothed by (1, 2, 1)/4. Empty
/// lists when every amplitude is the same (the measurement model's): no information.
fn clutter_amplitude_density(amplitudes: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let ln: Vec<Vec<f64>> = amplitudes.iter().map(|a| a.iter().map(|v| v.max(1e-6).ln()).collect()).collect();
    let all = ln.iter().flatten().copied();
    let (lo, hi) = all.clone().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
    if hi - lo <= 1e-9 {
        return vec![Vec::new(); amplitudes.len()];
    }
    let bins = ((hi - lo) / AMPLITUDE_BIN).ceil() as usize + 3;
    let bin = |v: f64| ((v - lo) / AMPLITUDE_BIN) as usize + 1;
    let mut count = vec![0.0; bins];
    for v in all.clone() {
        count[bin(v).min(bins - 2)] += 1.0;
    }
    let n = all.count() as f64;
    let density: Vec<f64> = (0..bins)
        .map(|k| {
            (0.5 * count[k] + 0.25 * (if k > 0 { count[k - 1] } else { 0.0 } + count.get(k + 1).copied().unwrap_or(0.0)))
                / (n * AMPLITUDE_BIN)
        })
        .collect();
    ln.iter().map(|l| l.iter().map(|&v| density[bin(v).min(bins - 2)].max(1e-9).ln()).collect()).collect()
}

/// Bin width of the clutter's log-amplitude histogram, nats.
const AMPLITUDE_BIN: f64 = 0.25;

/// The gain ln(1 − q + q·N(ξ*; μ, σ²)/λ·A) − ln(1 − q) of static track `t` at prediction μ
/// over a miss, A its amplitude ratio ([`amplitude_gain`]), for the echo ξ* within `gate`·σ
/// that gives the most (0 when none).
fn gain_at(t: &Track, mu: f64, p: &Pred, sigma: f64, e: &Echoes, s: &EchoSlamSettings) -> f64 {
    let reach = s.gate_sigmas * sigma;
    let a = p.ln_peak(sigma, e.lambda) - p.ln_miss;
    within(e.d, mu - reach, mu + reach)
        .map(|i| (a - 0.5 * ((e.d[i] - mu) / sigma).powi(2) + amplitude_gain(t, mu, e, i, s)).exp().ln_1p())
        .fold(0.0, f64::max)
}

/// The score S(x) on `grid`, up to a constant: the odometry prior plus each track's gain over
/// a miss. The three interpretations of a tentative group explain one echo, so the group
/// contributes the best of them (a mixture), not their sum: a static echo, which its static
/// interpretation explains at every x, then adds the same everywhere instead of voting twice
/// for "the robot did not move".
#[allow(clippy::too_many_arguments)]
fn grid_scores(
    live: &Live,
    grid: &[f64],
    x_pred: f64,
    sigma_pred: f64,
    e: &Echoes,
    preds: &[Pred],
    range_m: f64,
    st: &EchoSlamSettings,
) -> Vec<f64> {
    let gate = st.gate_sigmas;
    let step = if grid.len() > 1 { grid[1] - grid[0] } else { 1.0 };
    let (lo, hi) = (grid[0], grid[grid.len() - 1]);
    let mut s: Vec<f64> = grid.iter().map(|&x| odometry_prior(x, x_pred, sigma_pred)).collect();
    // Per grid point, the product of the tracks' gain factors 1 + a·e^{−z²/2}: one logarithm
    // per point at the end instead of one per track (Σ ln = ln Π).
    let mut factor = vec![1.0; grid.len()];
    // Per tentative group: the gain of its static member (the same at every x), and the grid
    // stretch its point members touch with their best a·e^{−z²/2} there.
    let mut groups: std::collections::BTreeMap<u32, (f64, usize, Vec<f64>)> = std::collections::BTreeMap::new();
    let mut best: Vec<f64> = Vec::new();
    for (t, p) in live.tracks.iter().zip(preds) {
        // A bump narrower than the grid would fall between its points: blur it to the step.
        let sigma = p.sigma.max(step);
        if t.kind == TrackKind::Static {
            if let Some(g) = t.group {
                groups.entry(g).or_insert((0.0, 0, Vec::new())).0 = gain_at(t, t.value, p, sigma, e, st);
            }
            continue;
        }
        let reach = gate * sigma;
        // gain = ln(1 + a_i·e^{−z²/2}) for echo i, a_i = peak·A_i/(1 − q) with A_i its
        // amplitude ratio ([`amplitude_gain`]); at a grid point the best bump counts.
        let a = (p.ln_peak(sigma, e.lambda) - p.ln_miss).exp();
        // Bump centres x = v ∓ ξ for the echoes that can be this track's within the window,
        // with their a_i.
        let v = t.value;
        let mut centres: Vec<(f64, f64)> = Vec::new();
        for i in within(e.d, v - hi - reach, v - lo + reach) {
            centres.push((v - e.d[i], a * amplitude_gain(t, v - e.d[i], e, i, st).exp()));
        }
        for i in within(e.d, lo - v - reach, hi - v + reach) {
            centres.push((v + e.d[i], a * amplitude_gain(t, v + e.d[i], e, i, st).exp()));
        }
        if centres.is_empty() {
            continue;
        }
        let k0 = (((centres.iter().map(|c| c.0).fold(f64::INFINITY, f64::min) - reach - lo) / step).floor().max(0.0)) as usize;
        let k1 =
            ((((centres.iter().map(|c| c.0).fold(f64::NEG_INFINITY, f64::max) + reach - lo) / step).ceil()) as usize + 1).min(grid.len());
        if k0 >= k1 {
            continue;
        }
        // Per grid point, the largest a_i·e^{−z²/2} (0 where none reaches or out of range): the
        // best bump's gain, for ln(1 + ·) is increasing.
        best.clear();
        best.resize(k1 - k0, 0.0);
        for &(c, ac) in &centres {
            let lo_k = (((c - reach - lo) / step).floor().max(k0 as f64)) as usize;
            let hi_k = ((((c + reach - lo) / step).ceil()) as usize + 1).min(k1);
            if lo_k >= hi_k {
                continue;
            }
            // e^{−z²/2} along the grid by its ratio recurrence: with d_k = grid[k] − c on the
            // uniform step h, g_{k+1} = g_k·r_k and r_{k+1} = r_k·e^{−h²/σ²}, three
            // exponentials per bump instead of one per grid point (the products drift from
            // the direct values by a few ulps over a bump's points).
            let d0 = grid[lo_k] - c;
            let mut g = (-0.5 * (d0 / sigma).powi(2)).exp();
            let mut r = (-(2.0 * d0 * step + step * step) / (2.0 * sigma * sigma)).exp();
            let r_step = (-(step / sigma).powi(2)).exp();
            for k in lo_k..hi_k {
                let slot = &mut best[k - k0];
                // A bump no higher than the slot's best cannot raise it (e^{−z²/2} ≤ 1).
                if ac > *slot && (grid[k] - c).abs() <= reach && in_range((v - grid[k]).abs(), range_m) {
                    *slot = slot.max(ac * g);
                }
                g *= r;
                r *= r_step;
            }
        }
        match t.group {
            None => {
                for (k, g) in best.iter().enumerate() {
                    multiply(&mut factor[k0 + k], &mut s[k0 + k], 1.0 + g);
                }
            }
            Some(g) => {
                let entry = groups.entry(g).or_insert((0.0, 0, Vec::new()));
                // Merge this member's stretch into the group's (the union of the two).
                let (start, vals) = (&mut entry.1, &mut entry.2);
                if vals.is_empty() {
                    *start = k0;
                    vals.extend_from_slice(&best);
                } else {
                    let (lo_k, hi_k) = ((*start).min(k0), (*start + vals.len()).max(k1));
                    let mut merged = vec![0.0; hi_k - lo_k];
                    for (k, v) in vals.iter().enumerate() {
                        merged[*start + k - lo_k] = *v;
                    }
                    for (k, v) in best.iter().enumerate() {
                        let m = &mut merged[k0 + k - lo_k];
                        *m = m.max(*v);
                    }
                    *start = lo_k;
                    *vals = merged;
                }
            }
        }
    }
    // A group adds ln(1 + a·e^{−z²/2}) of its best point member less its static's gain, where
    // positive: the factor (1 + a·e^{−z²/2})·e^{−g}, where above 1.
    for (g_static, start, vals) in groups.values() {
        let miss = (-g_static).exp();
        for (k, v) in vals.iter().enumerate() {
            let ratio = (1.0 + v) * miss;
            if ratio > 1.0 {
                multiply(&mut factor[start + k], &mut s[start + k], ratio);
            }
        }
    }
    for (sk, f) in s.iter_mut().zip(&factor) {
        *sk += f.ln();
    }
    s
}

/// Multiplies a grid point's running product of gain factors by `ratio` (≥ 1), moving it
/// into the point's score `s` as a logarithm once it passes 1e200, far below overflow
/// whatever the next factor.
fn multiply(factor: &mut f64, s: &mut f64, ratio: f64) {
    *factor *= ratio;
    if *factor > 1e200 {
        *s += factor.ln();
        *factor = 1.0;
    }
}

/// Assigns the echoes to tracks at robot position `x`, one to one, greedily by likelihood
/// gain over a miss, with each track's σ floored at `sigma_floor` (the resolution `x` is known
/// to). Echoes within the gate whose gain is negative are assigned only to tentative tracks
/// and only when `lenient`. Returns (track index, echo index, gain) triples.
#[allow(clippy::too_many_arguments)]
fn assign(
    live: &Live,
    x: f64,
    e: &Echoes,
    preds: &[Pred],
    range_m: f64,
    s: &EchoSlamSettings,
    sigma_floor: f64,
    lenient: bool,
) -> Vec<(usize, usize, f64)> {
    let gate = s.gate_sigmas;
    let mut cands: Vec<(usize, usize, f64)> = Vec::new();
    for (k, (t, p)) in live.tracks.iter().zip(preds).enumerate() {
        let (mu, _) = t.predict(x);
        let sigma = p.sigma.max(sigma_floor);
        if !in_range(mu, range_m + gate * sigma) {
            continue;
        }
        let near = within(e.d, mu - gate * sigma, mu + gate * sigma);
        if near.is_empty() {
            continue;
        }
        let ln_peak = p.ln_peak(sigma, e.lambda);
        for i in near {
            let z = (e.d[i] - mu) / sigma;
            let gain = ln_peak - 0.5 * z * z - p.ln_miss + amplitude_gain(t, x, e, i, s);
            if gain > 0.0 || (lenient && !t.confirmed()) {
                cands.push((k, i, gain));
            }
        }
    }
    cands.sort_by(|a, b| b.2.total_cmp(&a.2).then(a.0.cmp(&b.0)).then(a.1.cmp(&b.1)));
    let mut used_echo = vec![false; e.d.len()];
    let mut used_track = vec![false; live.tracks.len()];
    let mut used_group: Vec<u32> = Vec::new();
    let mut out = Vec::new();
    for (k, i, g) in cands {
        let group = live.tracks[k].group;
        if used_echo[i] || used_track[k] || group.is_some_and(|g| used_group.contains(&g)) {
            continue;
        }
        used_echo[i] = true;
        used_track[k] = true;
        if let Some(g) = group {
            used_group.push(g);
        }
        out.push((k, i, g));
    }
    out
}

/// The reflector nearest the step's start that the robot crossed.
#[derive(Debug, Clone, Copy)]
struct Crossing {
    /// The robot's direction of motion: +1 or −1.
    direction: f64,
    /// Its position, m.
    at_m: f64,
    /// Its index in the hypothesis' tracks.
    track: usize,
}

/// The reflector the robot crossed first moving from `from` to `to`: of the point tracks of
/// `live` heard at two poses at least (confirmed or not: past an opaque manhole the next one is
/// often reached within three poses) between the two that it was heard approaching (last
/// heard within a step or two of them; a track merely lying between two poses was not
/// crossed), the nearest.
fn crossed(live: &Live, from: f64, to: f64, s: &EchoSlamSettings) -> Option<Crossing> {
    let (lo, hi) = if from <= to { (from, to) } else { (to, from) };
    let approach = s.crossing_approach_m.max(2.0 * (to - from).abs());
    let (track, c) = live
        .tracks
        .iter()
        .enumerate()
        .filter(|(_, c)| {
            (c.confirmed() || c.hits >= 2) && c.kind == TrackKind::Point && c.value > lo && c.value < hi && c.last_distance_m <= approach
        })
        .min_by(|a, b| (a.1.value - from).abs().total_cmp(&(b.1.value - from).abs()))?;
    Some(Crossing { direction: (to - from).signum(), at_m: c.value, track })
}

/// Whether point track `t` may have vanished because the robot crossed a reflector: it lies
/// beyond the reflector, in the direction of motion. An echo's path that detours through a
/// lateral exists only while its junction lies between the robot and the far feature, so
/// crossing the junction removes such copies, and the lateral's far end jumps to the other
/// side (its [`Track::mirror`]); nothing else may make a point vanish.
fn may_vanish(t: &Track, crossing: Option<Crossing>) -> bool {
    crossing.is_some_and(|c| t.kind == TrackKind::Point && (t.value - c.at_m) * c.direction > 1e-9)
}

/// Whether track `k` of `live` belongs to the world a crossing may replace: confirmed, and
/// not the crossed reflector. Tentative tracks are young enough to be of the new one (the
/// crossed reflector's far face, heard from the pose before, is one).
fn old_world(live: &Live, k: usize, crossing: Option<Crossing>) -> bool {
    crossing.is_some_and(|c| k != c.track && live.tracks[k].confirmed())
}

/// A priori probability that a crossed reflector is opaque: junctions and manholes alike.
const OPAQUE_PRIOR: f64 = 0.5;

/// The crossing's term of a step's score, ln(p + (1 − p)·e^W), given the prior probability p
/// that the crossed reflector is opaque ([`OPAQUE_PRIOR`]) and W, the log-likelihood
/// ratio of the old world, every confirmed track but the crossed reflector's ([`old_world`]:
/// their hits and misses, the misses of the points beyond it excepted: those may vanish either
/// way, [`may_vanish`]). It is the mixture over the reflector being opaque or not. A T junction
/// of equal pipes passes (2/3)² = 0.44 of an echo's amplitude on the round trip through it,
/// and what the robot heard stays audible; a manhole passes a few thousandths, and crossing it
/// replaces the whole acoustic world: what lay behind is hidden, what lay beyond it was heard
/// only by way of its near face (images in it, statics bracketing the robot between it and the
/// reflectors behind) and is gone, and the robot now hears a new cavity. So the opaque branch
/// keeps of the old world only the crossed reflector, its far face, and takes the echoes the
/// rest took as births or clutter (likelihood ratio 1); the transparent one scores the tracks
/// as usual. Choosing a branch by whether any old point is
/// heard would charge every miss behind a manhole as soon as one new echo lies where an old
/// point predicts; keeping the old world past an opaque crossing gave a shifted trajectory
/// its cheapest explanation of the new cavity's echoes, old confirmed tracks.
fn opacity_mixture(world: f64) -> f64 {
    (OPAQUE_PRIOR + (1.0 - OPAQUE_PRIOR) * world.exp()).ln()
}

/// Whether the opaque branch of [`opacity_mixture`] is the likelier: the old world's tracks
/// then retire (see [`advance`]) and their echoes are born again.
fn opaque(world: f64) -> bool {
    OPAQUE_PRIOR > (1.0 - OPAQUE_PRIOR) * world.exp()
}

/// The step's log-likelihood ratio at `x` given an assignment: the odometry prior, the
/// assigned echoes (ln(q·N/λ) and the amplitude ratio each), and for the other tracks
/// predicted in range the probability of their miss, ln(1 − q) — except those a
/// crossing may have removed ([`may_vanish`]), which retire at no cost. With a crossing, the
/// terms of the old world ([`old_world`]) enter the mixture over the crossed reflector being
/// opaque or not ([`opacity_mixture`]). Also whether the opaque branch is the likelier.
#[allow(clippy::too_many_arguments)]
fn step_score(
    live: &Live,
    x: f64,
    x_pred: f64,
    sigma_pred: f64,
    pairs: &[(usize, usize, f64)],
    preds: &[Pred],
    range_m: f64,
    cross: Option<Crossing>,
) -> (f64, bool) {
    let mut score = odometry_prior(x, x_pred, sigma_pred);
    let mut assigned = vec![false; live.tracks.len()];
    for p in pairs {
        assigned[p.0] = true;
    }
    let silent = |k: usize, t: &Track| !assigned[k] && in_range(t.predict(x).0, range_m) && !may_vanish(t, cross);
    // With a crossing, every confirmed track but the crossed reflector's belongs to the world
    // it may have replaced: its terms enter the opacity mixture.
    let replaceable = |k: usize| old_world(live, k, cross);
    let mut world = 0.0;
    for (k, (t, p)) in live.tracks.iter().zip(preds).enumerate() {
        if silent(k, t) {
            if replaceable(k) {
                world += p.ln_miss;
            } else {
                score += p.ln_miss;
            }
        }
    }
    // Each pair's gain is over a miss: its hit term is the gain plus ln(1 − q).
    for p in pairs {
        let hit = p.2 + preds[p.0].ln_miss;
        if replaceable(p.0) {
            world += hit;
        } else {
            score += hit;
        }
    }
    match cross {
        Some(_) => (score + opacity_mixture(world), opaque(world)),
        None => (score, false),
    }
}

/// Refines a candidate position known to `resolution`: assign at that resolution, least
/// squares on the assigned point echoes and the odometry prior, assign again at the tracks' σ.
#[allow(clippy::too_many_arguments)]
fn refine(
    live: &Live,
    x0: f64,
    resolution: f64,
    x_pred: f64,
    sigma_pred: f64,
    e: &Echoes,
    preds: &[Pred],
    range_m: f64,
    s: &EchoSlamSettings,
    fixed: bool,
    lenient: bool,
) -> Step {
    let mut x = x0;
    let mut pairs = assign(live, x, e, preds, range_m, s, resolution, lenient);
    if !fixed {
        for _ in 0..2 {
            let (mut num, mut den) = (x_pred / (sigma_pred * sigma_pred), 1.0 / (sigma_pred * sigma_pred));
            for &(k, i, _) in &pairs {
                let t = &live.tracks[k];
                if t.kind == TrackKind::Point {
                    let side = (t.value - x).signum();
                    let w = 1.0 / (preds[k].sigma * preds[k].sigma);
                    num += w * (t.value - side * e.d[i]);
                    den += w;
                }
            }
            x = num / den;
            pairs = assign(live, x, e, preds, range_m, s, 0.0, lenient);
        }
    }
    let crossing = crossed(live, live.x, x, s);
    let (score, opaque) = step_score(live, x, x_pred, sigma_pred, &pairs, preds, range_m, crossing);
    // Past an opaque reflector the echoes the old world's tracks took are births or clutter,
    // and there is no lateral to leave mirrors.
    let (mirrors, mirror_gain) = match crossing {
        Some(c) if opaque => {
            pairs.retain(|p| !old_world(live, p.0, Some(c)));
            (Vec::new(), 0.0)
        }
        _ => mirrors(live, x, crossing, e, &pairs, range_m, s),
    };
    let score = score + mirror_gain;
    let assignments = pairs
        .iter()
        .map(|&(k, i, _)| {
            let tr = &live.tracks[k];
            Assignment { echo: i, track: tr.id, kind: tr.kind, side: tr.predict(x).1 }
        })
        .collect();
    Step { x, assignments, crossing, opaque, mirrors, score }
}

/// The mirrors ([`Track::mirror`]) a step to `x` creates, and the log-likelihood ratio their
/// echoes add: for every point the crossing removes (see [`may_vanish`]) that was heard at
/// the last pose, unheard now and within `max_lateral_m` of the crossed reflector, its mirror,
/// which takes the free echo nearest its prediction when that echo's likelihood ratio beats
/// a miss. The jumped far end appears at the crossing itself; born instead, it would have to
/// earn its confirmation again while a trajectory shifted by the lateral's length explains it
/// with a confirmed track.
fn mirrors(
    live: &Live,
    x: f64,
    crossing: Option<Crossing>,
    e: &Echoes,
    pairs: &[(usize, usize, f64)],
    range_m: f64,
    s: &EchoSlamSettings,
) -> (Vec<MirrorBirth>, f64) {
    let Some(c) = crossing else { return (Vec::new(), 0.0) };
    let (mut used, mut heard) = (vec![false; e.d.len()], vec![false; live.tracks.len()]);
    for p in pairs {
        (heard[p.0], used[p.1]) = (true, true);
    }
    let (mut out, mut gain) = (Vec::new(), 0.0);
    for (k, tr) in live.tracks.iter().enumerate() {
        let eligible = tr.confirmed()
            && tr.misses_in_row == 0
            && (tr.value - c.at_m).abs() <= s.max_lateral_m
            && tr.predict(x).0 <= range_m
            && may_vanish(tr, Some(c))
            && !heard[k];
        if !eligible {
            continue;
        }
        let m = Track::mirror(0, 0, 0, tr, &live.tracks[c.track], s.reflector_width_sigma_m, s.mirror_existence);
        let (mu, _) = m.predict(x);
        if !in_range(mu, range_m) {
            continue;
        }
        let p = pred(&m, x, s, e);
        let reach = s.gate_sigmas * p.sigma;
        let best = within(e.d, mu - reach, mu + reach)
            .filter(|&i| !used[i])
            .map(|i| (i, p.ln_peak(p.sigma, e.lambda) - 0.5 * ((e.d[i] - mu) / p.sigma).powi(2) - p.ln_miss))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((i, g)) = best {
            used[i] = true;
            gain += g.max(0.0);
        }
        out.push(MirrorBirth { far: k, near: c.track, echo: best.map(|b| b.0) });
    }
    (out, gain)
}

/// Candidate positions within `mode_drop` of the best, best first: the local maxima of S and
/// those of the echoes' evidence alone (S less the odometry `prior`, where positive). An
/// association whose gain is smaller than the prior's fall across its bump (one echo of a
/// reflector heard again from its other side, a step longer than the odometry says) makes no
/// maximum of S, yet is the position the later poses may confirm.
fn modes(grid: &[f64], scores: &[f64], prior: impl Fn(f64) -> f64, s: &EchoSlamSettings) -> Vec<f64> {
    let top = scores.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let evidence: Vec<f64> = grid.iter().zip(scores).map(|(&x, &v)| v - prior(x)).collect();
    let peak = |v: &[f64], k: usize| (k == 0 || v[k - 1] < v[k]) && (k + 1 == v.len() || v[k + 1] <= v[k]);
    let mut m: Vec<(f64, f64)> = (0..grid.len())
        .filter(|&k| scores[k] >= top - s.mode_drop && (peak(scores, k) || (evidence[k] > 0.0 && peak(&evidence, k))))
        .map(|k| (grid[k], scores[k]))
        .collect();
    m.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.total_cmp(&b.0)));
    m.truncate(s.modes_per_step);
    m.into_iter().map(|v| v.0).collect()
}

/// The counters that give tracks and groups unique ids.
struct Ids {
    track: u32,
    group: u32,
}

/// What a step does to a hypothesis' tracks.
struct Advanced {
    tracks: Vec<Track>,
    /// Assignments made after the step's scoring: the echoes born at this step (one per
    /// interpretation) and those the new mirrors took.
    births: Vec<Assignment>,
    /// Ids confirmed at this step.
    confirmed: Vec<u32>,
}

/// The child's tracks after a step: assigned tracks observe, tentative ones the robot moved
/// far enough from are confirmed (their siblings go), missed tentative tracks go, confirmed
/// ones retire after `max_misses` or once farther than `forget_m` (see [`forget_distance`]),
/// and unassigned echoes are born as tentative groups.
#[allow(clippy::too_many_arguments)]
fn advance(
    live: &Live,
    step: &Step,
    t: usize,
    e: &Echoes,
    range_m: f64,
    forget_m: f64,
    sigma_z: f64,
    s: &EchoSlamSettings,
    ids: &mut Ids,
) -> Advanced {
    let x = step.x;
    let mut tracks = live.tracks.clone();
    let mut heard = vec![false; tracks.len()];
    let mut used = vec![false; e.d.len()];
    let mut confirmed_groups: Vec<u32> = Vec::new();
    let mut confirmed = Vec::new();
    if step.crossing.is_some() {
        // The crossed reflector's transmission now enters or leaves every path: the
        // amplitudes are learnt again from this step's echoes.
        for tr in &mut tracks {
            tr.amplitude_samples = 0;
        }
    }
    // Tracks are kept sorted by id, births appended with growing ids.
    for a in &step.assignments {
        let Ok(k) = tracks.binary_search_by_key(&a.track, |tr| tr.id) else { continue };
        used[a.echo] = true;
        heard[k] = true;
        let tr = &mut tracks[k];
        tr.observe(x, e.d[a.echo], e.a[a.echo], sigma_z, s.reflector_width_sigma_m);
        if let Some(g) = tr.group
            && tr.ready(x, s.confirm_hits, s.confirm_motion_m)
        {
            tr.confirm();
            confirmed_groups.push(g);
            confirmed.push(tr.id);
        }
    }
    let cross = step.crossing;
    let mut keep = Vec::with_capacity(tracks.len() + 3 * e.d.len());
    for (k, mut tr) in tracks.into_iter().enumerate() {
        if tr.group.is_some_and(|g| confirmed_groups.contains(&g)) {
            continue;
        }
        // Past an opaque reflector only the reflector itself is left of the old world.
        if step.opaque && old_world(live, k, cross) {
            continue;
        }
        if !heard[k] {
            let mu = tr.predict(x).0;
            // A tentative interpretation must be heard at every pose where it could be until
            // confirmed (beyond the range it would otherwise linger forever); one predicted in
            // the blanked zone was neither heard nor missed.
            if !tr.confirmed() {
                if mu <= BLANK_M {
                    keep.push(tr);
                }
                continue;
            }
            // A point the crossing may have removed goes, even when the robot now lies so close
            // to it that its echo would be blanked; heard at the last pose, it leaves its
            // mirror.
            if mu <= range_m && may_vanish(&tr, cross) {
                continue;
            }
            if in_range(mu, range_m) {
                tr.miss(detection(&tr, e.detection, s), s.track_survival);
                if tr.misses_in_row > s.max_misses {
                    continue;
                }
            } else if mu > forget_m {
                continue;
            }
        }
        keep.push(tr);
    }
    let mut births = Vec::new();
    for mb in &step.mirrors {
        let mut m = Track::mirror(
            ids.track,
            ids.group,
            t,
            &live.tracks[mb.far],
            &live.tracks[mb.near],
            s.reflector_width_sigma_m,
            s.mirror_existence,
        );
        ids.track += 1;
        ids.group += 1;
        if let Some(i) = mb.echo {
            used[i] = true;
            let side = m.predict(x).1;
            m.observe(x, e.d[i], e.a[i], sigma_z, s.reflector_width_sigma_m);
            m.confirm();
            confirmed.push(m.id);
            births.push(Assignment { echo: i, track: m.id, kind: TrackKind::Point, side });
        }
        keep.push(m);
    }
    for i in (0..e.d.len()).filter(|&i| !used[i]) {
        let g = ids.group;
        ids.group += 1;
        for (kind, sign) in [(TrackKind::Point, 1.0), (TrackKind::Point, -1.0), (TrackKind::Static, 0.0)] {
            keep.push(Track::tentative(ids.track, g, kind, sign, t, x, e.d[i], e.a[i], sigma_z, s.tentative_existence));
            births.push(Assignment { echo: i, track: ids.track, kind, side: sign });
            ids.track += 1;
        }
    }
    if keep.len() > s.max_tracks {
        // Pathological echo sets: keep the best-established tracks.
        keep.sort_by_key(|t| std::cmp::Reverse((t.confirmed(), t.hits, t.id)));
        keep.truncate(s.max_tracks);
        keep.sort_by_key(|t| t.id);
    }
    Advanced { tracks: keep, births, confirmed }
}

/// How far from the robot a confirmed track is forgotten, m: beyond the sensing range by more
/// than the longest step the search can take (the odometry's, or the reference's when guided)
/// and its window, it cannot be predicted in range at the next pose. Forgetting it keeps a
/// hypothesis' tracks to those within reach (a sliding window of the map), so the pass costs
/// the same per pose on a 7.5 km route as on a 50 m one; the echoes it took stay in the
/// lineage's assignments for the joint solve. A robot that drives back to a reflector it left
/// that far behind meets it as a new track (an approximation: such a return is not a loop
/// closure for the sequential pass).
fn forget_distance(input: &Input, search: Search, sigma_u: f64, sigma_z: f64, s: &EchoSlamSettings) -> f64 {
    let longest = |steps: &mut dyn Iterator<Item = f64>| steps.fold(0.0_f64, |m, u| m.max(u.abs()));
    let (step, spread) = match search.around {
        Around::Odometry => (longest(&mut input.odometry.iter().copied()), sigma_u),
        Around::Guided { reference, sigma_m } => (longest(&mut reference.windows(2).map(|w| w[1] - w[0])), sigma_m.max(sigma_z)),
    };
    input.range_m + step + (s.window_sigmas * spread).min(s.max_window_m)
}

/// How the pass searches: where each new pose is looked for, and how echoes are assigned.
#[derive(Debug, Clone, Copy)]
pub struct Search<'a> {
    /// Where each new pose is looked for.
    pub around: Around<'a>,
    /// Whether tentative tracks may take echoes whose likelihood ratio is below their miss's
    /// (needed to confirm any track in dense echo sets, where a tentative's ratio never
    /// exceeds its miss). Either way the hypotheses are scored by the same likelihood.
    pub lenient: bool,
    /// What a first solution showed of the survey; `None` before any: every echo of a pose
    /// is weighed as clutter (n/range) and every track has the prior detection probability.
    pub shown: Option<Shown>,
}

/// What a solution shows of the survey that the pass's likelihood needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shown {
    /// The density of echoes no track explains (clutter and births) that a hit is weighed
    /// against, per metre (`echo_slam::new_echo_density`).
    pub new_echoes_per_m: f64,
    /// The detection curve (`echo_slam::detection`), when the solution has enough tracks.
    pub detection: Option<Detection>,
}

/// Where the pass looks for each new pose.
#[derive(Debug, Clone, Copy)]
pub enum Around<'a> {
    /// Around the odometry's prediction, ± `window_sigmas`·σu.
    Odometry,
    /// Around a reference trajectory, moved with the hypothesis: pose t is searched within
    /// ± `window_sigmas`·σ of x_{t−1} + (ref_t − ref_{t−1}). The score still takes the
    /// odometry prior, so that hypotheses of every search compare.
    Guided {
        /// The reference positions.
        reference: &'a [f64],
        /// Its per-step uncertainty, m.
        sigma_m: f64,
    },
}

/// Runs the pass over `input` with echo noise `sigma_z`, searching as `search` says, and
/// returns the surviving hypotheses, best first.
pub fn run(input: &Input, sigma_z: f64, search: Search, s: &EchoSlamSettings) -> Vec<Hypothesis> {
    let n = input.echoes.len();
    let sigma_u = input.sigma_u().max(sigma_z);
    let range = input.range_m;
    let mut ids = Ids { track: KNOWN_START_ID + 1, group: 0 };
    let mut nodes: Vec<Node> = Vec::new();
    let ln_clutter_amplitude = clutter_amplitude_density(&input.amplitudes);
    let echoes_at = |t: usize| Echoes {
        d: &input.echoes[t],
        a: &input.amplitudes[t],
        ln_clutter_amplitude: &ln_clutter_amplitude[t],
        lambda: search.shown.map_or((input.echoes[t].len().max(1) as f64 / range).max(1e-3), |f| f.new_echoes_per_m),
        sigma_z,
        detection: search.shown.and_then(|f| f.detection),
    };
    // Pose 0 is the known start, beside the reflector the robot entered at when it is known;
    // the start's echoes are assigned to it or born.
    let known: Vec<Track> =
        input.start_reflector_m.map(|p| Track::known(KNOWN_START_ID, p, s.start_reflector_sigma_m)).into_iter().collect();
    let root = Live { node: 0, x: input.start_m, tracks: known, score: 0.0 };
    let e0 = echoes_at(0);
    let preds0: Vec<Pred> = root.tracks.iter().map(|tr| pred(tr, input.start_m, s, &e0)).collect();
    let step0 = refine(&root, input.start_m, 0.0, input.start_m, sigma_u, &e0, &preds0, range, s, true, search.lenient);
    let forget_m = forget_distance(input, search, sigma_u, sigma_z, s);
    let first = advance(&root, &step0, 0, &e0, range, forget_m, sigma_z, s, &mut ids);
    let mut assignments0 = step0.assignments.clone();
    assignments0.extend(first.births);
    nodes.push(Node { parent: None, x: input.start_m, assignments: assignments0, confirmed: root.tracks.iter().map(|t| t.id).collect() });
    let mut beam = vec![Live { node: 0, x: input.start_m, tracks: first.tracks, score: step0.score }];
    let grid_step = (sigma_z / 2.0).max(1e-3);
    for t in 1..n {
        let e = echoes_at(t);
        let last = t + 1 == n;
        // Each hypothesis' children depend on it alone: they are searched side by side and
        // gathered in beam order, so the result does not depend on the thread count.
        let search_children = |(h, live): (usize, &Live)| -> Vec<(f64, usize, Step)> {
            let mut children: Vec<(f64, usize, Step)> = Vec::new();
            let x_pred = live.x + input.odometry[t - 1];
            let preds: Vec<Pred> = live.tracks.iter().map(|tr| pred(tr, x_pred, s, &e)).collect();
            // With the end known, the last pose is also tried at the end itself, beside the
            // modes of its window: which of them fits is decided after the pass, by the end's
            // evidence under each association's joint solve (`batch::end_evidence`).
            if let (true, Some(end)) = (last, input.end_m) {
                let st = refine(live, end, 0.0, x_pred, sigma_u, &e, &preds, range, s, true, search.lenient);
                children.push((live.score + st.score, h, st));
            }
            let (centre, spread) = match search.around {
                Around::Odometry => (x_pred, sigma_u),
                Around::Guided { reference, sigma_m } => (live.x + reference[t] - reference[t - 1], sigma_m.max(sigma_z)),
            };
            let half = (s.window_sigmas * spread).min(s.max_window_m);
            let count = ((2.0 * half / grid_step).ceil() as usize + 1).min(s.max_grid);
            let step = 2.0 * half / (count - 1).max(1) as f64;
            let grid: Vec<f64> = (0..count).map(|k| centre - half + k as f64 * step).collect();
            let scores = grid_scores(live, &grid, x_pred, sigma_u, &e, &preds, range, s);
            for x0 in modes(&grid, &scores, |x| odometry_prior(x, x_pred, sigma_u), s) {
                let st = refine(live, x0, step, x_pred, sigma_u, &e, &preds, range, s, false, search.lenient);
                children.push((live.score + st.score, h, st));
            }
            children
        };
        let mut children: Vec<(f64, usize, Step)> = beam.par_iter().enumerate().flat_map_iter(search_children).collect();
        children.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.x.total_cmp(&b.2.x)));
        let mut next: Vec<Live> = Vec::new();
        // A child far behind the best of the pose does not carry on, however few are left: see
        // the module doc.
        let floor = children.first().map_or(f64::NEG_INFINITY, |c| c.0) - s.beam_drop_nats;
        for (score, h, st) in children {
            if next.len() >= s.beam || score < floor {
                break;
            }
            if next.iter().any(|l| (l.x - st.x).abs() < s.dedupe_sigmas * sigma_z) {
                continue;
            }
            let parent = &beam[h];
            let adv = advance(parent, &st, t, &e, range, forget_m, sigma_z, s, &mut ids);
            let mut assignments = st.assignments;
            assignments.extend(adv.births);
            nodes.push(Node { parent: Some(parent.node), x: st.x, assignments, confirmed: adv.confirmed });
            next.push(Live { node: nodes.len() - 1, x: st.x, tracks: adv.tracks, score });
        }
        beam = next;
    }
    beam.iter()
        .map(|l| {
            let (mut x, mut assignments, mut confirmed) = (Vec::with_capacity(n), Vec::with_capacity(n), Vec::new());
            let mut k = Some(l.node);
            while let Some(i) = k {
                x.push(nodes[i].x);
                assignments.push(nodes[i].assignments.clone());
                confirmed.extend_from_slice(&nodes[i].confirmed);
                k = nodes[i].parent;
            }
            x.reverse();
            assignments.reverse();
            confirmed.sort_unstable();
            Hypothesis { x, assignments, confirmed, score: l.score }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Log-amplitudes spread evenly over [−4, 0]: the clutter density of ln a is 1/4.
    fn spread_amplitudes() -> Vec<Vec<f64>> {
        vec![(0..4000).map(|k| (-4.0 * (k as f64 + 0.5) / 4000.0).exp()).collect()]
    }

    /// A pose without echoes at noise `sigma_z`, for predictions.
    fn no_echoes(sigma_z: f64) -> Echoes<'static> {
        Echoes { d: &[], a: &[], ln_clutter_amplitude: &[], lambda: 1.0, sigma_z, detection: None }
    }

    #[test]
    fn the_clutter_density_of_log_amplitudes_is_a_density() {
        let a = spread_amplitudes();
        let ln_p = clutter_amplitude_density(&a);
        // Away from the edges (where smoothing spills over), the density is 1/4.
        for (v, lp) in a[0].iter().zip(&ln_p[0]) {
            if (-3.5..-0.5).contains(&v.ln()) {
                assert!((lp.exp() - 0.25).abs() < 0.01, "ln a {:.2}: density {:.3}", v.ln(), lp.exp());
            }
        }
        // Echoes that all carry the same amplitude (the measurement model's) carry no
        // information: no density, and no amplitude term.
        assert!(clutter_amplitude_density(&[vec![1.0; 20], vec![1.0; 5]]).iter().all(Vec::is_empty));
    }

    /// A confirmed point track at `p` heard `n` times from x < p with amplitude `a`.
    fn heard(id: u32, p: f64, a: f64, n: u32) -> Track {
        let mut t = Track::known(id, p, 0.05);
        for k in 0..n {
            let x = k as f64 * 0.5;
            t.observe(x, p - x, a, 0.02, 0.3);
        }
        t
    }

    #[test]
    fn an_echo_as_strong_as_its_track_is_likelier_than_clutter() {
        let a = spread_amplitudes();
        let ln_p = clutter_amplitude_density(&a);
        let e = Echoes { d: &[], a: &a[0], ln_clutter_amplitude: &ln_p[0], lambda: 1.0, sigma_z: 0.02, detection: None };
        let s = EchoSlamSettings::default();
        let track = heard(1, 10.0, 0.3, 5);
        let index_of = |amp: f64| a[0].iter().position(|v| (v.ln() - amp.ln()).abs() < 1e-3).unwrap();
        let matched = amplitude_gain(&track, 4.0, &e, index_of(0.3), &s);
        let weak = amplitude_gain(&track, 4.0, &e, index_of(0.03), &s);
        assert!(matched > 0.5, "{matched}");
        // Ten times weaker: less likely than clutter, but never below the outlier floor ln w.
        assert!(weak < 0.0 && weak >= s.amplitude_outlier.ln() - 1e-12, "{weak}");
        // Heard from the other side of its reflector, the track's amplitude says nothing.
        assert_eq!(amplitude_gain(&track, 12.0, &e, index_of(0.03), &s), 0.0);
    }

    #[test]
    fn amplitudes_decide_between_two_tracks_whose_echoes_overlap() {
        // A strong reflector at 10 and a weak one at 10.06, seen from 5; the strong echo lies
        // at 5.05 (nearer the weak track's prediction), the weak echo at 5.01. By distance
        // alone each track takes the echo nearest it; with amplitudes each takes its own.
        let s = EchoSlamSettings::default();
        let live = Live { node: 0, x: 3.0, tracks: vec![heard(1, 10.0, 0.5, 5), heard(2, 10.06, 0.03, 5)], score: 0.0 };
        let d = [5.01, 5.05];
        let amplitudes = [0.03, 0.5];
        let survey = vec![[0.5, 0.03, 0.2, 0.1, 0.05, 0.01, 0.3, 0.02].to_vec(), amplitudes.to_vec()];
        let ln_p = clutter_amplitude_density(&survey);
        let preds: Vec<Pred> = live.tracks.iter().map(|t| pred(t, 5.0, &s, &no_echoes(0.02))).collect();
        let pairs = |ln_clutter_amplitude: &[f64]| {
            let e = Echoes { d: &d, a: &amplitudes, ln_clutter_amplitude, lambda: 0.5, sigma_z: 0.02, detection: None };
            let mut p: Vec<(usize, usize)> = assign(&live, 5.0, &e, &preds, 40.0, &s, 0.0, false).iter().map(|p| (p.0, p.1)).collect();
            p.sort_unstable();
            p
        };
        assert_eq!(pairs(&[]), vec![(0, 0), (1, 1)]);
        assert_eq!(pairs(&ln_p[1]), vec![(0, 1), (1, 0)]);
    }

    #[test]
    fn a_track_out_of_reach_is_forgotten_and_one_within_reach_kept() {
        // Range 20 m; odometry steps of 2.5 m, σu 0.5: reach 20 + 2.5 + 4·0.5 = 24.5 m.
        let s = EchoSlamSettings::default();
        let input = Input::without_amplitudes(vec![vec![]; 3], vec![2.5, 2.5], 0.1, 0.5, 0.0, None, 20.0);
        let odometry = Search { around: Around::Odometry, lenient: false, shown: None };
        let forget_m = forget_distance(&input, odometry, 0.5, 0.1, &s);
        assert!((forget_m - 24.5).abs() < 1e-12, "{forget_m}");
        // Guided by a reference with 3 m steps, σ 0.3: 20 + 3 + 4·0.3.
        let guided = Search { around: Around::Guided { reference: &[0.0, 3.0, 5.0], sigma_m: 0.3 }, lenient: false, shown: None };
        assert!((forget_distance(&input, guided, 0.5, 0.1, &s) - 24.2).abs() < 1e-12);
        // From x = 30: one track 22 m behind (out of range, back in range after one step
        // backwards), one 25 m behind, and one heard now 10 m ahead is missed.
        let live =
            Live { node: 0, x: 27.5, tracks: vec![heard(1, 8.0, 0.3, 3), heard(2, 5.0, 0.3, 3), heard(3, 40.0, 0.3, 3)], score: 0.0 };
        let step = Step { x: 30.0, assignments: Vec::new(), crossing: None, opaque: false, mirrors: Vec::new(), score: 0.0 };
        let e = Echoes { d: &[], a: &[], ln_clutter_amplitude: &[], lambda: 0.1, sigma_z: 0.1, detection: None };
        let mut ids = Ids { track: 10, group: 0 };
        let out = advance(&live, &step, 2, &e, 20.0, forget_m, 0.1, &s, &mut ids);
        let kept: Vec<u32> = out.tracks.iter().map(|t| t.id).collect();
        assert_eq!(kept, vec![1, 3]);
        // Out of range but within reach, a track is kept as it was: not charged a miss.
        assert_eq!(out.tracks[0].misses_in_row, live.tracks[0].misses_in_row);
        assert_eq!(out.tracks[1].misses_in_row, live.tracks[2].misses_in_row + 1);
    }

    /// A confirmed point track at `p` heard three times from `xs` (all on one side of it).
    fn heard_from(id: u32, p: f64, xs: [f64; 3]) -> Track {
        let mut t = Track::known(id, p, 0.05);
        for x in xs {
            t.observe(x, (p - x).abs(), 0.5, 0.02, 0.3);
        }
        t
    }

    #[test]
    fn a_step_scores_each_hit_by_its_likelihood_ratio_and_each_miss_by_its_probability() {
        let s = EchoSlamSettings::default();
        // Tracks at 10 and 20, robot at 5: the echo of the first is heard, the second missed.
        let live = Live { node: 0, x: 3.0, tracks: vec![heard(1, 10.0, 0.5, 3), heard(2, 20.0, 0.5, 3)], score: 0.0 };
        let d = [5.02];
        let e = Echoes { d: &d, a: &[1.0], ln_clutter_amplitude: &[], lambda: 0.2, sigma_z: 0.05, detection: None };
        let preds: Vec<Pred> = live.tracks.iter().map(|t| pred(t, 5.0, &s, &no_echoes(0.05))).collect();
        let pairs = assign(&live, 5.0, &e, &preds, 30.0, &s, 0.0, false);
        assert_eq!(pairs.iter().map(|p| (p.0, p.1)).collect::<Vec<_>>(), vec![(0, 0)]);
        let (score, _) = step_score(&live, 5.0, 5.0, 0.5, &pairs, &preds, 30.0, None);
        // Computed from the model's densities: q·N(ξ; μ, σ²)/λ for the hit, 1 − q for the miss.
        let (a, b) = (&preds[0], &preds[1]);
        let normal = (-0.5 * (0.02 / a.sigma).powi(2)).exp() / ((2.0 * std::f64::consts::PI).sqrt() * a.sigma);
        let expected = (a.q * normal / 0.2).ln() + (1.0 - b.q).ln();
        assert!((score - expected).abs() < 1e-9, "{score} vs {expected}");
    }

    #[test]
    fn a_tentative_interpretation_in_the_blanked_zone_survives_unheard() {
        let s = EchoSlamSettings::default();
        // Robot at 5, a confirmed track at 10 heard; two tentative points, one predicted 0.2 m
        // away (inside the blanked 0.4 m, where no echo can be reported) and one 3 m away.
        let blanked = Track::tentative(3, 7, TrackKind::Point, 1.0, 0, 3.0, 2.2, 0.5, 0.02, 0.3);
        let audible = Track::tentative(4, 8, TrackKind::Point, 1.0, 0, 3.0, 5.0, 0.5, 0.02, 0.3);
        let live = Live { node: 0, x: 3.0, tracks: vec![heard(1, 10.0, 0.5, 3), blanked, audible], score: 0.0 };
        let d = [5.0];
        let e = Echoes { d: &d, a: &[1.0], ln_clutter_amplitude: &[], lambda: 0.2, sigma_z: 0.02, detection: None };
        let step = Step {
            x: 5.0,
            assignments: vec![Assignment { echo: 0, track: 1, kind: TrackKind::Point, side: 1.0 }],
            crossing: None,
            opaque: false,
            mirrors: Vec::new(),
            score: 0.0,
        };
        let mut ids = Ids { track: 10, group: 10 };
        let out = advance(&live, &step, 1, &e, 30.0, 40.0, 0.02, &s, &mut ids);
        let kept: Vec<u32> = out.tracks.iter().map(|t| t.id).collect();
        assert_eq!(kept, vec![1, 3]);
    }

    #[test]
    fn the_points_behind_a_crossed_reflector_retire_when_none_is_heard_through_it() {
        let s = EchoSlamSettings::default();
        // The start reflector at −0.1 heard from behind, a manhole at 5 heard approaching; the
        // robot steps from 4.5 to 6 across the manhole.
        let start = heard_from(1, -0.1, [0.5, 1.5, 2.5]);
        let manhole = heard_from(2, 5.0, [2.5, 3.5, 4.5]);
        let live = Live { node: 0, x: 4.5, tracks: vec![start, manhole], score: 0.0 };
        let preds: Vec<Pred> = live.tracks.iter().map(|t| pred(t, 6.0, &s, &no_echoes(0.02))).collect();
        let after = |d: &[f64]| {
            let ones = vec![1.0; d.len()];
            let e = Echoes { d, a: &ones, ln_clutter_amplitude: &[], lambda: 0.2, sigma_z: 0.02, detection: None };
            let step = refine(&live, 6.0, 0.0, 6.0, 0.5, &e, &preds, 30.0, &s, true, false);
            assert!(step.crossing.is_some_and(|c| c.track == 1), "the manhole is crossed");
            let mut ids = Ids { track: 10, group: 10 };
            let out = advance(&live, &step, 1, &e, 30.0, 40.0, 0.02, &s, &mut ids);
            (out.tracks.iter().any(|t| t.id == 1), step)
        };
        // Only the manhole's echo from its far side: the manhole is opaque, the start goes,
        // and its silence costs ln(p + (1 − p)(1 − q)) rather than a miss.
        let (kept, step) = after(&[1.0]);
        assert!(!kept);
        let pairs: Vec<(usize, usize, f64)> = step.assignments.iter().map(|a| (1, a.echo, 0.0)).collect();
        let (with, _) = step_score(&live, 6.0, 6.0, 0.5, &pairs, &preds, 30.0, step.crossing);
        let (without, _) = step_score(&live, 6.0, 6.0, 0.5, &pairs, &preds, 30.0, None);
        let q = preds[0].q;
        assert!((with - without - ((0.5 + 0.5 * (1.0 - q)).ln() - (1.0 - q).ln())).abs() < 1e-9);
        // The start heard through it as well: transparent, and the start stays.
        let (kept, _) = after(&[1.0, 6.1]);
        assert!(kept);
    }

    #[test]
    fn past_an_opaque_reflector_an_old_point_explains_no_new_echo() {
        let s = EchoSlamSettings::default();
        // Five reflectors behind a manhole at 5 and an image of one of them in it at 8, all
        // heard approaching; the robot steps from 4.5 to 6 across the manhole.
        let mut tracks: Vec<Track> =
            [-0.1, 0.6, 1.3, 2.0, 2.7].iter().enumerate().map(|(k, &p)| heard_from(k as u32 + 1, p, [3.5, 4.0, 4.5])).collect();
        tracks.push(heard_from(6, 5.0, [2.5, 3.5, 4.5]));
        tracks.push(heard_from(7, 8.0, [2.5, 3.5, 4.5]));
        let live = Live { node: 0, x: 4.5, tracks, score: 0.0 };
        let preds: Vec<Pred> = live.tracks.iter().map(|t| pred(t, 6.0, &s, &no_echoes(0.02))).collect();
        let after = |d: &[f64]| {
            let ones = vec![1.0; d.len()];
            let e = Echoes { d, a: &ones, ln_clutter_amplitude: &[], lambda: 0.2, sigma_z: 0.02, detection: None };
            let step = refine(&live, 6.0, 0.0, 6.0, 0.5, &e, &preds, 30.0, &s, true, false);
            let mut ids = Ids { track: 10, group: 10 };
            let out = advance(&live, &step, 1, &e, 30.0, 40.0, 0.02, &s, &mut ids);
            (step, out)
        };
        // The manhole's far face, and one new echo where the image predicts (2 m ahead): the
        // five silences outweigh that hit, the manhole is opaque, the image goes with the rest
        // of the old world, and the echo is born.
        let (step, out) = after(&[1.0, 2.0]);
        assert!(step.opaque);
        assert!(step.assignments.iter().all(|a| a.track == 6), "{:?}", step.assignments);
        assert_eq!(out.tracks.iter().filter(|t| t.confirmed()).map(|t| t.id).collect::<Vec<_>>(), vec![6]);
        assert!(out.births.iter().any(|b| b.echo == 1));
        // The old world heard through it as well: transparent, and the image keeps its echo.
        let (step, out) = after(&[1.0, 2.0, 3.3, 4.0, 4.7, 5.4, 6.1]);
        assert!(!step.opaque);
        assert!(step.assignments.iter().any(|a| a.track == 7 && a.echo == 1));
        assert_eq!(out.tracks.iter().filter(|t| t.confirmed()).count(), 7);
    }

    #[test]
    fn an_echo_too_weak_to_raise_a_maximum_on_the_priors_slope_is_still_a_candidate() {
        let s = EchoSlamSettings::default();
        let grid: Vec<f64> = (0..=400).map(|k| k as f64 * 0.01).collect();
        let prior = |x: f64| -(x - 1.0_f64).powi(2) / (2.0 * 0.25);
        // A bump of 0.3 nats and σ 0.1 at 2.5, where the prior falls 6 nats per metre.
        let scores: Vec<f64> = grid.iter().map(|&x| prior(x) + 0.3 * (-0.5 * ((x - 2.5) / 0.1_f64).powi(2)).exp()).collect();
        let local_maxima = (1..grid.len() - 1).filter(|&k| scores[k] > scores[k - 1] && scores[k] >= scores[k + 1]).count();
        assert_eq!(local_maxima, 1, "only the prior's peak is a maximum of S");
        let m = modes(&grid, &scores, prior, &s);
        assert!((m[0] - 1.0).abs() < 1e-9, "{m:?}");
        assert!(m.iter().any(|&x| (x - 2.5).abs() < 0.015), "{m:?}");
        // Without the bump, the prior's peak is the only candidate.
        let flat: Vec<f64> = grid.iter().map(|&x| prior(x)).collect();
        assert_eq!(modes(&grid, &flat, prior, &s).len(), 1);
    }
}

//! *estimate-feature-relations* (eq. 10): the relative position of two poses from the maximum
//! of the correlation of their feature sets over a shift,
//! u^z_{t1,t2} = argmax_δ C((x_{t1}, l_{t1}), (x_{t2} + δ, l_{t2})).
//!
//! Hypotheses are relative to their pose (r = m − x), so the same feature seen from both poses
//! satisfies r₁ − r₂ = x₂ − x₁ = δ. The correlation is a sum of Gaussian kernels of width
//! σ_c = √2·σz over all hypothesis pairs with matching lateral length:
//! C(δ) = Σ exp(−((r₁ − r₂ − δ)² + (l₁ − l₂)²)/(2σ_c²)).
//! Its maximum is found on a grid of σ_c/2 over the search window (the kernel sum is smooth
//! at that scale), then refined by three mean-shift steps. Only hypothesis pairs whose shift
//! r₁ − r₂ falls in the window contribute, so the cost is that of the matches, not of all pairs.
//!
//! The correlation is multimodal (features repeat, mirror images), so the search is restricted
//! to shifts the odometry allows, predicted ± `window_sigmas`·σ_pred with
//! σ_pred = σu·√(t₂ − t₁), and a constraint is kept only when its peak is strong (at least
//! `min_score` matched features) and unambiguous (at least `min_ratio` times the best peak
//! elsewhere). Its standard deviation is σ_c/√score: the mean of `score` matches.

use super::features::{Hypothesis, hypotheses, mirrored};

/// Settings of the relation search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelationSettings {
    /// Pose pairs at most this many steps apart are related (default 12).
    pub max_gap: usize,
    /// Half-width of the search window in σ_pred (default 3).
    pub window_sigmas: f64,
    /// Smallest half-width of the window in m (default 1).
    pub min_window_m: f64,
    /// Fewest matched features for a constraint (default 1.5).
    pub min_score: f64,
    /// Best peak over the best peak elsewhere in the window (default 1.5).
    pub min_ratio: f64,
    /// The same ratio for poses in different sections (default 3; Advanced only). A lateral
    /// between two poses duplicates every echo that passes it: the detour into the lateral and
    /// back adds its length l, so echoes from beyond it return at ξ and ξ + l (and ξ + 2l),
    /// with comparable amplitudes (4/9 against 2/3 at an equal T). Their correlation then has
    /// a second peak l away from the true shift, and in realistic echo sets (tested on
    /// networks/lab.toml from WAVs) that ghost peak often comes close to the true one. Pairs
    /// across a section boundary must therefore be twice as unambiguous.
    pub cross_section_ratio: f64,
}

impl Default for RelationSettings {
    fn default() -> Self {
        Self { max_gap: 12, window_sigmas: 3.0, min_window_m: 1.0, min_score: 1.5, min_ratio: 1.5, cross_section_ratio: 3.0 }
    }
}

/// The best shift in a window, with its score.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Match {
    /// δ = x₂ − x₁ in m.
    pub shift_m: f64,
    /// Kernel sum at the peak (≈ matched features).
    pub score: f64,
    /// Best kernel sum farther than 4σ_c from the peak.
    pub runner_up: f64,
}

/// Most grid points of the correlation search.
const MAX_GRID: usize = 2000;

/// Maximises C(δ) over δ ∈ [lo, hi]; `b` must be sorted by r.
pub fn best_shift(a: &[Hypothesis], b: &[Hypothesis], sigma_c: f64, lo: f64, hi: f64) -> Option<Match> {
    let reach = 3.0 * sigma_c;
    let mut cands: Vec<(f64, f64)> = Vec::new();
    // Candidate shifts d = r₁ − r₂ in the window: with b sorted by r, each hypothesis of a
    // meets only the few of b whose r lies in [r₁ − hi, r₁ − lo] (± reach).
    for p in a {
        let start = b.partition_point(|q| q.r < p.r - hi - reach);
        for q in &b[start..] {
            if q.r > p.r - lo + reach {
                break;
            }
            let dl = p.l - q.l;
            if dl.abs() <= reach {
                cands.push((p.r - q.r, (-0.5 * dl * dl / (sigma_c * sigma_c)).exp()));
            }
        }
    }
    if cands.is_empty() {
        return None;
    }
    cands.sort_by(|x, y| x.0.total_cmp(&y.0));
    let density = |delta: f64| -> f64 {
        let s = cands.partition_point(|c| c.0 < delta - reach);
        cands[s..]
            .iter()
            .take_while(|c| c.0 <= delta + reach)
            .map(|c| c.1 * (-0.5 * (c.0 - delta).powi(2) / (sigma_c * sigma_c)).exp())
            .sum()
    };
    // C(δ) on a grid of σ_c/2 over the window, then mean-shift steps from its maximum.
    let step = sigma_c / 2.0;
    let n_grid = ((hi - lo) / step).ceil().max(0.0) as usize + 1;
    // (With a window of more than MAX_GRID steps — a tiny σz — the candidates themselves are
    // the grid: the kernel sum peaks next to them.)
    let points: Vec<f64> = if n_grid <= MAX_GRID {
        (0..n_grid).map(|k| (lo + k as f64 * step).min(hi)).collect()
    } else {
        cands.iter().map(|c| c.0).filter(|&d| d >= lo && d <= hi).collect()
    };
    let grid: Vec<(f64, f64)> = points.into_iter().map(|g| (g, density(g))).collect();
    let &(start, top) = grid.iter().max_by(|x, y| x.1.total_cmp(&y.1))?;
    if top <= 0.0 {
        return None;
    }
    let mut best = start;
    for _ in 0..3 {
        let s = cands.partition_point(|c| c.0 < best - reach);
        let (mut num, mut den) = (0.0, 0.0);
        for c in cands[s..].iter().take_while(|c| c.0 <= best + reach) {
            let k = c.1 * (-0.5 * (c.0 - best).powi(2) / (sigma_c * sigma_c)).exp();
            num += k * c.0;
            den += k;
        }
        if den > 0.0 {
            best = (num / den).clamp(lo, hi);
        }
    }
    let score = density(best);
    let runner_up = grid.iter().filter(|c| (c.0 - best).abs() > 4.0 * sigma_c).map(|c| c.1).fold(0.0, f64::max);
    Some(Match { shift_m: best, score, runner_up })
}

/// A relative-pose measurement between poses i < j.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Relation {
    /// Earlier pose.
    pub i: usize,
    /// Later pose.
    pub j: usize,
    /// Measured x_j − x_i.
    pub shift_m: f64,
    /// Standard deviation.
    pub sigma_m: f64,
}

/// How a pose pair's echo sets become feature hypotheses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum View {
    /// Simple algorithm: the mirrored sets {−ξ, ξ}.
    Mirrored,
    /// Advanced algorithm: (x, l) hypotheses, after removing the echoes the two poses share.
    /// An echo at the same distance (within `common_gate_m`) in both sets says nothing about
    /// their relative position: it is a static echo of a section both poses lie in (static
    /// echoes mostly survive a lateral, since most feature pairs stay on either side of the
    /// robot), or a chance coincidence. Left in, static echoes pile up at δ = 0 and outvote
    /// the true shift. The removal is done only when δ = 0 lies in the search window: echo
    /// sets are dense, so it also removes real echoes that happen to coincide, and where
    /// δ = 0 is not searched the static echoes cannot win.
    Lateral {
        /// Longest lateral considered, m.
        max_lateral_m: f64,
        /// Echoes of the two sets closer than this are removed from both, m.
        common_gate_m: f64,
    },
}

/// The hypotheses of one echo set under `view`, sorted by r (as [`best_shift`] expects).
fn features_of(view: View, echoes: &[f64]) -> Vec<Hypothesis> {
    let mut f = match view {
        View::Mirrored => mirrored(echoes),
        View::Lateral { max_lateral_m, .. } => hypotheses(echoes, max_lateral_m),
    };
    f.sort_by(|p, q| p.r.total_cmp(&q.r));
    f
}

/// Relations between all pose pairs at most `max_gap` apart whose correlation peak in the
/// window predicted ± `window_sigmas`·σ passes the tests. `predicted(i, j)` gives the predicted
/// shift and its standard deviation; `section_of[t]`, when given, the section of pose t (pairs
/// in different sections are held to `cross_section_ratio`). Each pose's hypotheses are built once; a pair whose window
/// contains δ = 0 (Advanced) gets its own, without the shared echoes.
pub fn relations(
    echoes: &[Vec<f64>],
    view: View,
    sigma_z_m: f64,
    predicted: &(dyn Fn(usize, usize) -> (f64, f64) + Sync),
    section_of: Option<&[usize]>,
    s: &RelationSettings,
) -> Vec<Relation> {
    use rayon::prelude::*;
    let sigma_c = std::f64::consts::SQRT_2 * sigma_z_m;
    let n = echoes.len();
    let cache: Vec<Vec<Hypothesis>> = echoes.par_iter().map(|z| features_of(view, z)).collect();
    let pair = |i: usize, j: usize| -> Option<Relation> {
        let (pred, sd) = predicted(i, j);
        let half = (s.window_sigmas * sd).max(s.min_window_m);
        let (lo, hi) = (pred - half, pred + half);
        let m = match view {
            View::Lateral { common_gate_m, .. } if lo <= common_gate_m && hi >= -common_gate_m => {
                let only = |x: &[f64], y: &[f64]| -> Vec<f64> {
                    x.iter().copied().filter(|&v| !y.iter().any(|&w| (v - w).abs() <= common_gate_m)).collect()
                };
                best_shift(
                    &features_of(view, &only(&echoes[i], &echoes[j])),
                    &features_of(view, &only(&echoes[j], &echoes[i])),
                    sigma_c,
                    lo,
                    hi,
                )
            }
            _ => best_shift(&cache[i], &cache[j], sigma_c, lo, hi),
        }?;
        let ratio = match section_of {
            Some(sec) if sec[i] != sec[j] => s.cross_section_ratio,
            _ => s.min_ratio,
        };
        (m.score >= s.min_score && m.score >= ratio * m.runner_up).then(|| Relation {
            i,
            j,
            shift_m: m.shift_m,
            sigma_m: sigma_c / m.score.sqrt(),
        })
    };
    (0..n).into_par_iter().flat_map_iter(|i| (i + 1..(i + 1 + s.max_gap).min(n)).filter_map(move |j| pair(i, j))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shift_between_two_views_of_one_map_is_found() {
        // Features at 0, 7 (lateral 2), 15 (lateral 2), 25; poses at 3 and 5.5.
        let feats = |x: f64| {
            let mut z: Vec<f64> = [0.0, 7.0, 15.0, 25.0].iter().map(|m: &f64| (m - x).abs()).collect();
            z.push((7.0 - x).abs() + 2.0);
            z.push((15.0 - x).abs() + 2.0);
            super::super::features::hypotheses(&z, 10.0)
        };
        let mut b = feats(5.5);
        b.sort_by(|p, q| p.r.total_cmp(&q.r));
        let m = best_shift(&feats(3.0), &b, 0.14, 0.0, 6.0).unwrap();
        assert!((m.shift_m - 2.5).abs() < 1e-6, "{m:?}");
        // All six echoes match (plus consistent pairs); the best other shift scores lower.
        assert!(m.score >= 6.0 && m.score > m.runner_up, "{m:?}");
    }
}

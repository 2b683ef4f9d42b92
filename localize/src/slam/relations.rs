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
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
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
}

impl Default for RelationSettings {
    fn default() -> Self {
        Self { max_gap: 12, window_sigmas: 3.0, min_window_m: 1.0, min_score: 1.5, min_ratio: 1.5 }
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

/// e^x for the kernel sums, by range reduction x = k·ln 2 + r (|r| ≤ ln2/2) and a degree-12
/// Taylor polynomial: within 2e-16 relative of `f64::exp` over the range used here, and about
/// twice as fast (the kernel sums are most of the relation search). Arguments are clamped to
/// [−700, 700].
fn fast_exp(x: f64) -> f64 {
    const LN2_HI: f64 = 0.693_147_180_369_123_8;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    let x = x.clamp(-700.0, 700.0);
    let k = (x * std::f64::consts::LOG2_E).round();
    let r = (x - k * LN2_HI) - k * LN2_LO;
    // 1/n! for n = 12 down to 0.
    const INV_FACTORIAL: [f64; 13] = [
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ];
    let mut p = INV_FACTORIAL[0];
    for c in &INV_FACTORIAL[1..] {
        p = p * r + c;
    }
    p * f64::from_bits(((k as i64 + 1023) as u64) << 52)
}

/// Most points of a dense correlation grid (64 k: half a megabyte); wider windows are cut to
/// where the candidates are, and summed sparsely beyond that.
const MAX_GRID: usize = 1 << 16;

/// Maximises C(δ) over δ ∈ [lo, hi]; `a` and `b` must be sorted by r.
pub fn best_shift(a: &[Hypothesis], b: &[Hypothesis], sigma_c: f64, lo: f64, hi: f64) -> Option<Match> {
    let reach = 3.0 * sigma_c;
    let mut cands: Vec<(f64, f64)> = Vec::new();
    // Candidate shifts d = r₁ − r₂ in the window: with a and b sorted by r, each hypothesis
    // of a meets only the few of b whose r lies in [r₁ − hi, r₁ − lo] (± reach), and that
    // stretch of b only moves forward.
    let mut start = 0;
    for p in a {
        while start < b.len() && b[start].r < p.r - hi - reach {
            start += 1;
        }
        for q in &b[start..] {
            if q.r > p.r - lo + reach {
                break;
            }
            let dl = p.l - q.l;
            if dl.abs() <= reach {
                cands.push((p.r - q.r, fast_exp(-0.5 * dl * dl / (sigma_c * sigma_c))));
            }
        }
    }
    if cands.is_empty() {
        return None;
    }
    // The kernel sum at one shift, and one mean-shift step, by a scan of the candidates (a
    // few hundred: cheaper than sorting them).
    let near = |delta: f64| cands.iter().filter(move |c| (c.0 - delta).abs() <= reach);
    let kernel = |c: &(f64, f64), delta: f64| c.1 * fast_exp(-0.5 * (c.0 - delta).powi(2) / (sigma_c * sigma_c));
    let density = |delta: f64| -> f64 { near(delta).map(|c| kernel(c, delta)).sum() };
    // C(δ) on a grid of σ_c/2 over the window, then mean-shift steps from its maximum.
    let step = sigma_c / 2.0;
    let n_grid = ((hi - lo) / step).ceil().max(0.0) as usize + 1;
    let grid: Vec<(f64, f64)> = if n_grid <= MAX_GRID {
        kernel_sum_on_grid(&cands, lo, hi, step, n_grid, sigma_c)
    } else {
        // A wide window (a huge σu, a tiny σz): only its stretch within reach of a candidate
        // can be non-zero, so the grid is cut to that stretch (its points stay those of the
        // whole window); if that is still wide, only the points near a candidate are summed.
        let (dmin, dmax) = cands.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), c| (a.min(c.0), b.max(c.0)));
        let k0 = ((dmin - reach - lo) / step).floor().max(0.0);
        let k1 = ((dmax + reach - lo) / step).ceil().min((n_grid - 1) as f64).max(k0);
        let (lo_cut, hi_cut) = (lo + k0 * step, (lo + k1 * step).min(hi));
        let n_cut = (k1 - k0) as usize + 1;
        if n_cut <= MAX_GRID {
            kernel_sum_on_grid(&cands, lo_cut, hi_cut, step, n_cut, sigma_c)
        } else {
            sparse_kernel_sum(&cands, lo_cut, hi_cut, step, n_cut, sigma_c)
        }
    };
    let &(start, top) = grid.iter().max_by(|x, y| x.1.total_cmp(&y.1))?;
    if top <= 0.0 {
        return None;
    }
    let mut best = start;
    for _ in 0..3 {
        let (num, den) = near(best).fold((0.0, 0.0), |(n, d), c| {
            let k = kernel(c, best);
            (n + k * c.0, d + k)
        });
        if den > 0.0 {
            best = (num / den).clamp(lo, hi);
        }
    }
    let score = density(best);
    let runner_up = grid.iter().filter(|c| (c.0 - best).abs() > 4.0 * sigma_c).map(|c| c.1).fold(0.0, f64::max);
    Some(Match { shift_m: best, score, runner_up })
}

/// C(δ) at δ_k = min(lo + k·step, hi), k < n: each candidate (d, w) adds w·e^{−(δ_k − d)²/2σ²}
/// to the points within 3σ of it. Along the uniform grid the Gaussian obeys
/// e_{k+1} = e_k·r_k, r_{k+1} = r_k·e^{−step²/σ²}, so a candidate costs two exponentials rather
/// than one per point; the last point, clamped to `hi`, is summed directly.
fn kernel_sum_on_grid(cands: &[(f64, f64)], lo: f64, hi: f64, step: f64, n: usize, sigma: f64) -> Vec<(f64, f64)> {
    let reach = 3.0 * sigma;
    let two_var = 2.0 * sigma * sigma;
    let q = fast_exp(-step * step / (sigma * sigma));
    let mut sum = vec![0.0; n];
    // Points lo + k·step that are exact (the last may be clamped).
    let uniform = if lo + (n - 1) as f64 * step <= hi { n } else { n - 1 };
    for &(d, w) in cands {
        let k0 = ((d - reach - lo) / step).ceil().max(0.0) as usize;
        let k1 = (((d + reach - lo) / step).floor().max(-1.0) + 1.0) as usize;
        let k1 = k1.min(uniform);
        if k0 >= k1 {
            continue;
        }
        let x = lo + k0 as f64 * step - d;
        let mut e = w * fast_exp(-x * x / two_var);
        let mut r = fast_exp(-(2.0 * x * step + step * step) / two_var);
        for v in &mut sum[k0..k1] {
            *v += e;
            e *= r;
            r *= q;
        }
    }
    if uniform < n {
        sum[n - 1] = cands.iter().filter(|c| (c.0 - hi).abs() <= reach).map(|c| c.1 * fast_exp(-(c.0 - hi).powi(2) / two_var)).sum();
    }
    (0..n).map(|k| ((lo + k as f64 * step).min(hi), sum[k])).collect()
}

/// C(δ_k) as [`kernel_sum_on_grid`] gives it, at the grid points within 3σ of a candidate
/// only: time and memory follow the candidates, not the width of the window.
fn sparse_kernel_sum(cands: &[(f64, f64)], lo: f64, hi: f64, step: f64, n: usize, sigma: f64) -> Vec<(f64, f64)> {
    let reach = 3.0 * sigma;
    let two_var = 2.0 * sigma * sigma;
    let mut terms: Vec<(usize, f64)> = Vec::new();
    for &(d, w) in cands {
        let k0 = ((d - reach - lo) / step).ceil().max(0.0) as usize;
        let k1 = ((((d + reach - lo) / step).floor().max(-1.0) + 1.0) as usize).min(n);
        for k in k0..k1 {
            let x = (lo + k as f64 * step).min(hi) - d;
            terms.push((k, w * fast_exp(-x * x / two_var)));
        }
    }
    terms.sort_by_key(|t| t.0);
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut last = usize::MAX;
    for (k, v) in terms {
        if k == last {
            if let Some(o) = out.last_mut() {
                o.1 += v;
            }
        } else {
            out.push(((lo + k as f64 * step).min(hi), v));
            last = k;
        }
    }
    out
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
/// shift and its standard deviation. Each pose's hypotheses are built once; a pair whose window
/// contains δ = 0 (Advanced) gets its own, without the shared echoes.
pub fn relations(
    echoes: &[Vec<f64>],
    view: View,
    sigma_z_m: f64,
    predicted: &(dyn Fn(usize, usize) -> (f64, f64) + Sync),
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
        (m.score >= s.min_score && m.score >= s.min_ratio * m.runner_up).then(|| Relation {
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
    fn fast_exp_matches_the_library_exp() {
        let mut worst: f64 = 0.0;
        for i in 0..=200_000 {
            let x = -60.0 + i as f64 * 65.0 / 200_000.0;
            worst = worst.max((fast_exp(x) - x.exp()).abs() / x.exp());
        }
        assert!(worst < 5e-16, "worst relative error {worst:e}");
        assert_eq!(fast_exp(0.0), 1.0);
    }

    /// The recurrence gives the same kernel sums as direct evaluation.
    #[test]
    fn the_sparse_kernel_sum_equals_the_dense_one_where_it_is_not_zero() {
        let cands = [(0.3, 1.0), (0.31, 0.5), (2.0, 0.7), (-1.0, 0.2)];
        let (lo, hi, sigma): (f64, f64, f64) = (-1.5, 2.5, 0.05);
        let step = sigma / 2.0;
        let n = ((hi - lo) / step).ceil() as usize + 1;
        let dense = kernel_sum_on_grid(&cands, lo, hi, step, n, sigma);
        let sparse = sparse_kernel_sum(&cands, lo, hi, step, n, sigma);
        assert!(sparse.len() < n / 2, "{} of {n} points", sparse.len());
        for &(g, v) in &sparse {
            let k = dense.iter().position(|d| (d.0 - g).abs() < 1e-12).unwrap();
            assert!((dense[k].1 - v).abs() < 1e-9 * v.max(1.0), "at {g}: {} vs {v}", dense[k].1);
        }
        let covered: f64 = dense.iter().filter(|d| !sparse.iter().any(|s| (s.0 - d.0).abs() < 1e-12)).map(|d| d.1).sum();
        assert!(covered < 1e-9, "{covered}");
    }

    #[test]
    fn kernel_sum_on_the_grid_equals_the_direct_sum() {
        let cands = vec![(-0.31, 1.0), (0.02, 0.5), (0.4, 0.8), (1.13, 1.0), (1.14, 0.3), (2.9, 1.0)];
        let sigma = 0.14;
        let (lo, hi, step): (f64, f64, f64) = (-0.5, 1.97, sigma / 2.0);
        let n = ((hi - lo) / step).ceil() as usize + 1;
        let got = kernel_sum_on_grid(&cands, lo, hi, step, n, sigma);
        assert_eq!(got.len(), n);
        for &(g, v) in &got {
            let direct: f64 = cands
                .iter()
                .filter(|c| (c.0 - g).abs() <= 3.0 * sigma)
                .map(|c| c.1 * (-0.5 * (c.0 - g).powi(2) / (sigma * sigma)).exp())
                .sum();
            assert!((v - direct).abs() < 1e-12, "at {g}: {v} vs {direct}");
        }
        assert_eq!(got[n - 1].0, hi);
    }

    #[test]
    fn the_shift_between_two_views_of_one_map_is_found() {
        // Features at 0, 7 (lateral 2), 15 (lateral 2), 25; poses at 3 and 5.5.
        let feats = |x: f64| {
            let mut z: Vec<f64> = [0.0, 7.0, 15.0, 25.0].iter().map(|m: &f64| (m - x).abs()).collect();
            z.push((7.0 - x).abs() + 2.0);
            z.push((15.0 - x).abs() + 2.0);
            super::super::features::hypotheses(&z, 10.0)
        };
        let sorted = |mut f: Vec<Hypothesis>| {
            f.sort_by(|p, q| p.r.total_cmp(&q.r));
            f
        };
        let m = best_shift(&sorted(feats(3.0)), &sorted(feats(5.5)), 0.14, 0.0, 6.0).unwrap();
        assert!((m.shift_m - 2.5).abs() < 1e-6, "{m:?}");
        // All six echoes match (plus consistent pairs); the best other shift scores lower.
        assert!(m.score >= 6.0 && m.score > m.runner_up, "{m:?}");
    }
}

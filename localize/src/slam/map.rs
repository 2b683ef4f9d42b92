//! *estimate-map* (eq. 11): the (x, l) probability map.
//!
//! p(M | (x^ξ, l^ξ)) = Π_{τ} Σ_{t∈τ} Σ_n N((x^n_t, l^n_t), Σz·I): per section, the feature
//! hypotheses of its poses (placed at x̂_t + r) summed as Gaussians; then the product over
//! sections. A true feature is seen consistently from every section, while mirror images and
//! chance pairings move between sections, so the product keeps the features. To keep the
//! product in [0, 1] and let one section's blind spot not erase a feature, each section's sum
//! is scaled to a maximum of 1 and floored at 0.05, and the product is replaced by the
//! geometric mean over the sections within sensing range of the cell. Mapped features are the
//! local maxima above `min_probability`.

use super::features::Hypothesis;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// What a mapped feature is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FeatureKind {
    /// A reflector on the route: a manhole, an end, a junction, a blockage, a joint (l = 0).
    Reflector,
    /// A lateral: a junction at x and a far end l along the branch.
    Lateral,
}

/// A mapped feature.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MappedFeature {
    /// Reflector or lateral.
    pub kind: FeatureKind,
    /// Position along the pipe, m.
    pub x_m: f64,
    /// Lateral length, m (0 for a reflector).
    pub l_m: f64,
    /// Standard deviation of the position, m (when the algorithm estimates it).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub sigma_x_m: Option<f64>,
    /// Standard deviation of the lateral length, m (laterals, when estimated).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub sigma_l_m: Option<f64>,
    /// Confidence in [0, 1]: the map value at the peak (advanced), the share of the poses that
    /// should hear it that did (echo-slam).
    pub probability: f64,
    /// Whether it is a true feature by the benchmark's matching rule (within 0.5 m in x and l of
    /// a true feature, or a reflector at a lateral's junction, a joint or a bend:
    /// [`super::metrics::TrueMap::explains`]); absent without truth.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub matched: Option<bool>,
}

/// The map on a grid, stored sparsely: only the cells some section raises above the floor
/// (0.05) are kept, so its memory follows the echoes, not the length of the survey.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbabilityMap {
    /// x of column 0, m.
    pub x0_m: f64,
    /// Cell size, m.
    pub cell_m: f64,
    /// Columns (x).
    pub nx: usize,
    /// Rows (l).
    pub nl: usize,
    /// The cells above the floor as (il·nx + ix, value), sorted by index (single precision:
    /// a long survey's map is large).
    cells: Vec<(u64, f32)>,
}

impl ProbabilityMap {
    /// Value at (ix, il); cells not stored are at or below the floor and read 0.
    pub fn at(&self, ix: usize, il: usize) -> f64 {
        let k = il as u64 * self.nx as u64 + ix as u64;
        self.cells.binary_search_by_key(&k, |c| c.0).map_or(0.0, |i| f64::from(self.cells[i].1))
    }

    /// The stored cells as (ix, il, value), in (l, x) order.
    pub fn cells(&self) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        self.cells.iter().map(|&(k, v)| ((k % self.nx as u64) as usize, (k / self.nx as u64) as usize, f64::from(v)))
    }
}

/// Builds the map from poses `x`, per-pose hypotheses and sections, over x ∈ [x_lo, x_hi].
/// A section only speaks for the cells within `range_m` (the sensing range) of its poses: the
/// geometric mean at a cell is over the sections that can hear it, so a long survey's map is
/// not erased by sections far away, and the cost grows with the survey, not with its square.
/// Memory and time follow the hypotheses (each touches a fixed stencil of cells), whatever
/// the span of `x`.
#[allow(clippy::too_many_arguments)]
pub fn estimate_map(
    x: &[f64],
    features: &[Vec<Hypothesis>],
    sections: &[Range<usize>],
    sigma_z_m: f64,
    x_lo: f64,
    x_hi: f64,
    max_lateral_m: f64,
    range_m: f64,
) -> ProbabilityMap {
    let cell = (sigma_z_m / 2.0).max(0.05);
    let nx = ((x_hi - x_lo) / cell).ceil() as usize + 1;
    let nl = (max_lateral_m / cell).ceil() as usize + 1;
    let floor = 0.05_f64;
    let reach = (3.0 * sigma_z_m / cell).ceil() as i64;
    let col = |v: f64| ((v - x_lo) / cell).round() as i64;
    let index = |ix: i64, il: i64| il as u64 * nx as u64 + ix as u64;
    // Each section's density is independent: computed in parallel, each giving its columns and
    // its (cell, ln(p/floor)) terms, then added in section order (the same sums whatever the
    // thread count).
    use rayon::prelude::*;
    let two_var = 2.0 * sigma_z_m * sigma_z_m;
    // (first column, end column, (cell, ln(p/floor)) terms sorted by cell) of each section.
    type Terms = (i64, i64, Vec<(u64, f32)>);
    let per_section: Vec<Terms> = sections
        .par_iter()
        .filter(|r| !r.is_empty())
        .map(|r| {
            let (lo, hi) = r.clone().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), t| (l.min(x[t]), h.max(x[t])));
            let c0 = col(lo - range_m).clamp(0, nx as i64 - 1);
            let c1 = col(hi + range_m).clamp(0, nx as i64 - 1) + 1;
            // The section's density at the cells its hypotheses reach, as (cell, term) pairs in
            // the order they are made; a stable sort by cell then sums each cell's terms in that
            // order.
            let mut m: Vec<(u64, f64)> = Vec::new();
            // The kernel is separable: exp(−(dx² + dl²)/2σ²) = gx·gl, one exponential per row
            // and per column of the stencil instead of one per cell.
            let mut gx = Vec::with_capacity(2 * reach as usize + 1);
            for t in r.clone() {
                for h in &features[t] {
                    let (fx, fl) = (x[t] + h.r, h.l);
                    let (cx, cl) = (col(fx), (fl / cell).round() as i64);
                    let (x0, x1) = ((cx - reach).max(c0), (cx + reach).min(c1 - 1));
                    gx.clear();
                    gx.extend((x0..=x1).map(|ix| {
                        let dx = x_lo + ix as f64 * cell - fx;
                        (-dx * dx / two_var).exp()
                    }));
                    for il in (cl - reach).max(0)..=(cl + reach).min(nl as i64 - 1) {
                        let dl = il as f64 * cell - fl;
                        let gl = (-dl * dl / two_var).exp();
                        for (ix, g) in (x0..=x1).zip(&gx) {
                            m.push((index(ix, il), g * gl));
                        }
                    }
                }
            }
            m.sort_by_key(|c| c.0);
            let mut summed: Vec<(u64, f64)> = Vec::new();
            for (k, v) in m {
                match summed.last_mut() {
                    Some(last) if last.0 == k => last.1 += v,
                    _ => summed.push((k, v)),
                }
            }
            let top = summed.iter().fold(0.0_f64, |a, &(_, b)| a.max(b));
            let mut terms = Vec::new();
            if top > 0.0 {
                for (k, v) in summed {
                    let p = v / top;
                    if p > floor {
                        terms.push((k, (p / floor).ln() as f32));
                    }
                }
            }
            (c0, c1, terms)
        })
        .collect();
    // How many sections hear column ix: those with c0 ≤ ix < c1.
    let mut starts: Vec<i64> = per_section.iter().map(|s| s.0).collect();
    let mut ends: Vec<i64> = per_section.iter().map(|s| s.1).collect();
    starts.sort_unstable();
    ends.sort_unstable();
    let hearing = |ix: i64| starts.partition_point(|&c| c <= ix) - ends.partition_point(|&c| c <= ix);
    let mut all: Vec<(u64, f32)> = per_section.into_iter().flat_map(|s| s.2).collect();
    all.sort_by_key(|c| c.0);
    let mut excess: Vec<(u64, f32)> = Vec::new();
    for (k, v) in all {
        match excess.last_mut() {
            Some(last) if last.0 == k => last.1 += v,
            _ => excess.push((k, v)),
        }
    }
    let cells = excess
        .into_iter()
        .filter(|&(_, e)| e != 0.0)
        .map(|(k, e)| {
            let c = hearing((k % nx as u64) as i64).min(u16::MAX as usize) as f64;
            (k, (floor.ln() + e as f64 / c).exp() as f32)
        })
        .collect();
    ProbabilityMap { x0_m: x_lo, cell_m: cell, nx, nl, cells }
}

/// Local maxima (3×3) of the map above `min_probability` (which must exceed the floor, so
/// that only stored cells can qualify).
pub fn map_features(map: &ProbabilityMap, min_probability: f64) -> Vec<MappedFeature> {
    let mut out = Vec::new();
    for (ix, il, v) in map.cells() {
        if v < min_probability {
            continue;
        }
        let mut is_max = true;
        for dl in -1i64..=1 {
            for dx in -1i64..=1 {
                let (a, b) = (ix as i64 + dx, il as i64 + dl);
                if (dx, dl) != (0, 0) && a >= 0 && b >= 0 && (a as usize) < map.nx && (b as usize) < map.nl {
                    let u = map.at(a as usize, b as usize);
                    // Ties go to the first cell in scan order.
                    if u > v || (u == v && (b, a) < (il as i64, ix as i64)) {
                        is_max = false;
                    }
                }
            }
        }
        if is_max {
            out.push(MappedFeature {
                kind: if il == 0 { FeatureKind::Reflector } else { FeatureKind::Lateral },
                x_m: map.x0_m + ix as f64 * map.cell_m,
                l_m: il as f64 * map.cell_m,
                sigma_x_m: None,
                sigma_l_m: None,
                probability: v,
                matched: None,
            });
        }
    }
    out.sort_by(|a, b| a.x_m.total_cmp(&b.x_m));
    out
}

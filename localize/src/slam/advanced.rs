//! The paper's Advanced algorithm (the journal's PGO2nd, Algorithm 1): sections
//! ([`crate::sections`]) → static-echo classification ([`super::classification`]) → (x, l)
//! hypotheses ([`super::features`]) → relative poses by correlation
//! ([`super::relations`]) → robust pose-graph optimisation ([`super::relation_graph`]) → the
//! (x, l) map ([`super::map`]).
//!
//! It runs with one set of settings whatever produced the echoes. One departure from the paper
//! is kept for echo sets detected in recordings, which are much richer than its measurement
//! model: only echoes at least `min_echo_amplitude` (default 0.25) of the strongest of their
//! recording are used. The weak echoes are joints (about 0.03 of a manhole's echo, and periodic:
//! every joint spacing) and reverberation of high order, which multiply chance coincidences in
//! the correlations. Measurement-level echo sets carry amplitude 1 and are unaffected.

use super::features::{Hypothesis, hypotheses};
use super::map::{estimate_map, map_features};
use super::relations::View;
use super::{Estimate, Input, PaperSettings, relation_graph};
use crate::sections::{partition, section_graph};
use rayon::prelude::*;

/// How far beyond the driven span the map reaches, m.
const MAP_MARGIN_M: f64 = 2.0;
/// Echoes two poses share within this many σz are left out of their correlation (see
/// [`View::Lateral`]).
const COMMON_GATE_SIGMAS: f64 = 3.0;
/// Local maxima of the map above this value are mapped features.
const MIN_FEATURE_PROBABILITY: f64 = 0.3;

/// Runs Advanced on `input` into `est`.
pub fn run(input: &Input, s: &PaperSettings, est: &mut Estimate) {
    let echoes = input.echoes_above(s.min_echo_amplitude);
    let graph = section_graph(&echoes, &input.odometry, input.sigma_z_m, input.range_m, &s.sections);
    let sections = partition(&graph, &s.sections);
    let classified = super::classification::classify(&echoes, &sections, input.sigma_z_m, &s.class);
    let view = View::Lateral { max_lateral_m: s.max_lateral_m, common_gate_m: COMMON_GATE_SIGMAS * input.sigma_z_m };
    let r = relation_graph::solve(input, &classified.first_order, view, s, &mut est.warnings);
    (est.x, est.sigma, est.constraints) = (r.x, r.sigma, r.constraints);
    let feats: Vec<Vec<Hypothesis>> = classified.first_order.par_iter().map(|z| hypotheses(z, s.max_lateral_m)).collect();
    // The map covers the driven span and MAP_MARGIN_M beyond it (the end manholes).
    let lo = est.x.iter().copied().fold(f64::INFINITY, f64::min) - MAP_MARGIN_M;
    let hi = est.x.iter().copied().fold(f64::NEG_INFINITY, f64::max) + MAP_MARGIN_M;
    let map = estimate_map(&est.x, &feats, &sections, input.sigma_z_m, lo, hi, s.max_lateral_m, input.range_m);
    est.features = map_features(&map, MIN_FEATURE_PROBABILITY);
    est.map = Some(map);
    est.sections = sections;
}

//! The paper's Simple algorithm (the journal's PGO1st): relative poses from the 1-D
//! correlation of mirrored echo sets {−ξ, ξ}, solved with the robust pose graph of
//! [`super::relation_graph`]. It assumes that static echoes have been removed and that the
//! robot passes no lateral; it has no defence against either.

use super::relations::View;
use super::{Estimate, Input, PaperSettings, relation_graph};

/// Runs Simple on `input` into `est`.
pub fn run(input: &Input, s: &PaperSettings, est: &mut Estimate) {
    let echoes = input.echoes_above(s.min_echo_amplitude);
    let r = relation_graph::solve(input, &echoes, View::Mirrored, s, &mut est.warnings);
    (est.x, est.sigma, est.constraints) = (r.x, r.sigma, r.constraints);
}

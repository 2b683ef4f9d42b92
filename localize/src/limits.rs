//! Sizes beyond which an input is refused before any work: shared by the survey reader
//! (`dataset::survey`) and the localizers (`slam`), so neither imports the other for them.

/// Largest distance any position, step, σ or range of an input may span, m (1000 km). Beyond
/// it a value is a unit or file error, not a survey, and would only cost memory.
pub const MAX_SPAN_M: f64 = 1.0e6;

/// Most poses of one input.
pub const MAX_POSES: usize = 1_000_000;

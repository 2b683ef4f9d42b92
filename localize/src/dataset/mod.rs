//! Dataset formats: what a robot records (survey.toml and WAVs), what the front-end writes
//! (echoes.json), and the simulator's ground truth (truth.json).

pub mod echoes;
pub mod folder;
pub mod survey;
pub mod truth;

//! # echopipe-evaluation
//!
//! How well the localizers of `echopipe-localize` work, measured on surveys made by
//! `echopipe-sim`:
//!
//! * [`sweep`]: the paper's evaluation (Figures 7 and 8, the journal's Table II) on the
//!   measurement-level simulator, which hands the localizer modelled echo sets;
//! * [`bench`]: the end-to-end benchmark: generated or given layouts are surveyed with real
//!   acoustics, the front end detects echoes in the recordings, and every algorithm localizes
//!   from them — the figures a user who tests the whole stack cares about;
//! * [`compare`]: two benchmark runs of the same surveys compared survey by survey, with a
//!   bootstrap interval on the change of each block's mean error rate;
//! * [`floor`]: the known-assignment floor, the least-squares estimate with every echo's true
//!   source, that the journal protocol's median errors are measured against;
//! * [`study`]: the detection studies (precision and recall of the front end against sensing
//!   duration, SNR and the sensor's radial position, the trends of the paper's Fig. 4);
//! * [`shard`]: deterministic shares of either for a batch scheduler, and the checks that let
//!   their outputs be merged into exactly what one unsharded run writes;
//! * [`table`]: the CSV tables both write (one row per trial and algorithm) and the statistics
//!   their summaries take.
//!
//! Determinism: every trial draws from its own random streams, derived from the run's seed and
//! the trial's index, and results are collected in job order, so the tables are byte-identical
//! whatever the thread count and however the work is sharded. Wall times, which cannot be, are
//! kept out of the result tables (see [`bench::TimingRow`]).

pub mod bench;
pub mod compare;
pub mod floor;
pub mod shard;
pub mod study;
pub mod sweep;
pub mod table;

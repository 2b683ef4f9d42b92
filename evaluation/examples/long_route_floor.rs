//! The known-assignment floor of a 7.5 km survey at measurement level, against echo-slam on
//! the same surveys: the setting of the localize bench's longest route (T = 3000 poses about
//! 2.5 m apart, a lateral of 1–5 m every 8–16 m, echoes within 75 m, σz = 0.1 m, up to four
//! false positives and one missed echo a pose, σu = 0.5 m, x₀ only) drawn by the measurement
//! simulator, which keeps each echo's source ([`evaluation::floor`]). Per trial, the median
//! pose error of the floor and of echo-slam, and their ratio (the target for echo-slam there: a
//! median error ≤ 0.066 m).
//!
//! `cargo run --release -p echopipe-evaluation --example long_route_floor [-- TRIALS [POSES]]`
//! (defaults: 3 trials of 3000 poses; about 11 s a trial on a 2-core machine, most of it the
//! floor's dense solve).

use evaluation::floor::known_assignment_estimate;
use localize::measurement_model::PipeMap;
use localize::slam::metrics::metrics;
use localize::slam::{Algorithm, Input, Localizer};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim::limits::Limits;
use sim::robot::measurements::{MeasurementSettings, simulate};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let arg = |i: usize, default: u64| std::env::args().nth(i).map_or(Ok(default), |a| a.parse::<u64>());
    let (trials, poses) = (arg(1, 3)?, arg(2, 3000)?);
    let length = poses as f64 * 2.5 + 1.0;
    // The localize bench's map: its seed, its draws.
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let map = PipeMap::laterals_every_8_to_16_m(length, || rng.random::<f64>());
    let settings = MeasurementSettings {
        sigma_z_m: 0.1,
        sigma_u_m: 0.5,
        theta_fp: 4,
        theta_fn: 1,
        max_range_m: Some(75.0),
        ..MeasurementSettings::default()
    };
    let checked = settings.check(length, &Limits::default())?;
    println!("| trial | poses | floor, m | echo-slam, m | ratio | echo-slam error rate |\n|---|---|---|---|---|---|");
    for trial in 0..trials {
        let run = simulate(&map, &checked, 1, trial);
        let truth = &run.trajectory.positions_m;
        let floor = metrics(&known_assignment_estimate(&run, 0.1, 0.5), truth);
        let input = Input::without_amplitudes(run.echoes.clone(), run.trajectory.odometry_m.clone(), 0.1, 0.5, truth[0], None, 75.0);
        let est = Localizer::default().localize(&input, Algorithm::EchoSlam, None)?;
        let slam = metrics(&est.x, truth);
        println!(
            "| {trial} | {} | {:.3} | {:.3} | {:.2} | {:.3} |",
            truth.len(),
            floor.median_error_m,
            slam.median_error_m,
            slam.median_error_m / floor.median_error_m,
            slam.error_rate
        );
    }
    Ok(())
}

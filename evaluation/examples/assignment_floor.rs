//! The known-assignment floor of the journal protocol (`long_pipe`, case d, θfp = θfn = 1,
//! x₀ only; the `noise1` and `noise2` sweeps: σz from 0.06 to 0.30 m at σu = 1.0 and 2.0 m)
//! against echo-slam on the same surveys: per setting, the median over the trials of each
//! trial's median pose error, for the floor ([`evaluation::floor`]) and for echo-slam, and
//! their ratio (the targets: ≤ 1.3 at σz = 0.06 m and ≤ 1.6 at 0.25 m).
//!
//! `cargo run --release -p echopipe-evaluation --example assignment_floor [-- TRIALS [SEED]]
//! [--without-statics]` (defaults: 50 trials and seed 1, as `echopipe sweep --figure noise1`
//! runs them; `--without-statics` drops the static echoes from both, to see how much of the
//! gap their association costs).

use evaluation::floor::known_assignment_estimate;
use evaluation::sweep::{figure_settings, run_trial};
use evaluation::table::median;
use localize::slam::Algorithm;
use localize::slam::metrics::metrics;
use rayon::prelude::*;
use sim::limits::Limits;
use sim::robot::measurements::simulate;
use sim::scenario::Scenario;
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let without_statics = args.iter().any(|a| a == "--without-statics");
    let numbers: Vec<u64> = args.iter().filter(|a| !a.starts_with("--")).map(|a| a.parse()).collect::<Result<_, _>>()?;
    let (trials, seed) = (numbers.first().copied().unwrap_or(50), numbers.get(1).copied().unwrap_or(1));
    let text = sim::network::shipped::text("long_pipe").ok_or("the long_pipe layout is shipped")?;
    let sc = Scenario::from_toml(text, "networks/long_pipe.toml, built in", Path::new("."))?;
    let route = sc.network.default_route()?;
    let map = route.map(&sc.network).pipe_map();
    println!("| σu, m | σz, m | floor, m | echo-slam, m | ratio |\n|---|---|---|---|---|");
    for figure in ["noise1", "noise2"] {
        for mut setting in figure_settings(figure).ok_or("a known figure")? {
            setting.algorithms = vec![Algorithm::EchoSlam];
            setting.measurement.with_static &= !without_statics;
            let m = &setting.measurement;
            let checked = m.check(route.length_m, &Limits::default())?;
            let per_trial: Vec<(f64, Option<f64>)> = (0..trials)
                .into_par_iter()
                .map(|t| {
                    let run = simulate(&map, &checked, seed, t);
                    let floor = known_assignment_estimate(&run, m.sigma_z_m, m.sigma_u_m);
                    let slam = run_trial(&setting, &checked, &map, seed, t).first().and_then(|r| r.median_error_m);
                    (metrics(&floor, &run.trajectory.positions_m).median_error_m, slam)
                })
                .collect();
            let floor = median(&per_trial.iter().map(|p| p.0).collect::<Vec<_>>()).unwrap_or(f64::NAN);
            let slam = median(&per_trial.iter().filter_map(|p| p.1).collect::<Vec<_>>()).unwrap_or(f64::NAN);
            println!("| {:.1} | {:.2} | {floor:.3} | {slam:.3} | {:.2} |", m.sigma_u_m, m.sigma_z_m, slam / floor);
        }
    }
    Ok(())
}

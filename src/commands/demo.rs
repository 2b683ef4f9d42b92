//! `echopipe demo`: the whole system on the shipped lab network — simulate a survey, detect
//! echoes in its WAVs, score them against the truth, localize with every algorithm (both pipe
//! ends known, as in the preprint: the lab's ends are manholes), and draw the layout, one
//! impulse response, the envelope stack, the trajectories and the (x, l) map.

use super::detect::{draw_survey_stack, run_front_end, score_against_truth};
use super::localize::{run_on, write_run};
use localize::slam::Algorithm;
use sim::acoustics::synthesizer::Synthesizer;
use sim::robot::dataset::{WriteOptions, write_dataset};
use sim::robot::settings::SurveySettings;
use std::path::PathBuf;

/// Arguments of `echopipe demo`.
#[derive(clap::Args)]
pub struct Args {
    /// Output folder (replaced if it holds an earlier demo).
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
    /// Layout to run on: a file, or a shipped layout by name (see `echopipe network --list`).
    #[arg(long, default_value = "lab")]
    pub network: PathBuf,
    /// Seed of the survey.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Runs the demo.
pub fn run(a: Args) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let sc = super::load_scenario(&a.network)?;
    let net = &sc.network;
    let route = net.default_route()?;
    super::ensure_dir(&a.out)?;
    let data = a.out.join("survey");
    let s = SurveySettings { seed: a.seed, ..sc.survey.clone() };
    let pb = crate::progress::bar(((route.length_m / s.step_m).ceil() + 2.0) as u64, "simulating");
    let summary =
        write_dataset(net, route.clone(), sc.synthesis.clone(), &s, &data, WriteOptions { write_ir: false, force: true }, &|_| pb.inc(1))?;
    pb.finish_and_clear();
    let (echoes, processed) = run_front_end(&data, localize::sensing::FrontEndSettings::default().threshold)?;
    echoes.write(&data.join("echoes.json"))?;
    let score = score_against_truth(&data, &echoes)?;
    crate::plot::svg_and_png(&a.out.join("network.svg"), |p| crate::plot::layout::draw(net, &route, p))?;
    let mid = route.length_m / 3.0;
    let ir = Synthesizer::new(net, route.clone(), sc.synthesis.clone()).impulse_response(mid)?;
    crate::plot::svg_and_png(&a.out.join("ir.svg"), |p| {
        crate::plot::ir::draw_single(ir.causal(), sc.synthesis.sample_rate_hz, net.medium.speed_of_sound_mps, &ir.arrivals, p)
    })?;
    draw_survey_stack(&data, &processed, &a.out.join("ir_stack"))?;
    let mut table = Vec::new();
    for alg in Algorithm::ALL {
        let run = run_on(&data, &echoes, alg, true)?;
        write_run(&run, &a.out.join(format!("localize_{}", alg.name())), "detected")?;
        table.push((
            alg,
            run.estimate.expected_error_rate(),
            run.metrics.ok_or_else(|| anyhow::anyhow!("{}: the demo survey has no truth.json", data.display()))?,
        ));
    }
    let detected: usize = echoes.recordings.iter().map(|r| r.distances_m.len()).sum();
    crate::say!("EchoPipe demo on {} ({}), route {} of {:.1} m", net.name, net.source, route.label(net), route.length_m);
    crate::say!();
    crate::say!("| stage | result |");
    crate::say!("|---|---|");
    crate::say!("| survey | {} recordings, mean SNR {:.1} dB, seed {} |", summary.recordings, summary.mean_snr_db, a.seed);
    crate::say!("| echoes detected | {detected} ({:.1} per recording) |", detected as f64 / summary.recordings as f64);
    crate::say!("| detection precision | {:.3} |", score.precision());
    crate::say!("| detection recall (first/second order) | {:.3} |", score.recall());
    crate::say!();
    crate::say!("| algorithm | error rate | expected | median error (m) | max error (m) |");
    crate::say!("|---|---|---|---|---|");
    for (alg, expected, m) in &table {
        crate::say!("| {} | {:.3} | {expected:.3} | {:.3} | {:.3} |", alg.name(), m.error_rate, m.median_error_m, m.max_error_m);
    }
    crate::say!();
    crate::say!("Expected: the error rate each estimate claims, the mean of its poses' chance to lie more than 0.5 m off.");
    crate::say!();
    crate::say!(
        "wrote {}: network.svg/.png, ir.svg/.png, ir_stack.svg/.png, localize_*/ (result.json, poses.csv, features.csv, trajectory.svg, map.svg/.png), survey/",
        a.out.display()
    );
    crate::say!("done in {:.1} s", started.elapsed().as_secs_f64());
    Ok(())
}

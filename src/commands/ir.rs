//! `echopipe ir`: impulse response and labelled arrivals at one position.

use localize::dataset::truth::Arrival;
use localize::files::{write_json_atomic, write_wav_f32};
use serde::Serialize;
use sim::acoustics::synthesizer::Synthesizer;
use std::path::PathBuf;

/// Arguments of `echopipe ir`.
#[derive(clap::Args)]
pub struct Args {
    /// Layout file (TOML).
    pub network: PathBuf,
    /// Robot position along the route, in m from its start (a negative value is read as a
    /// number, and refused as off the route).
    #[arg(long, allow_hyphen_values = true)]
    pub at: f64,
    /// Route as FROM..TO node ids (default: the layout's route, else its longest manhole-to-manhole route).
    #[arg(long)]
    pub route: Option<String>,
    /// Most reflections per path (default: the layout's [synthesis] max_order, else 4).
    #[arg(long)]
    pub max_order: Option<u32>,
    /// Output folder for ir.wav, arrivals.json and ir.svg/.png.
    #[arg(long)]
    pub out: PathBuf,
    /// Write into --out even when it holds a dataset.
    #[arg(long)]
    pub force: bool,
    /// Add the direct sound (a unit pulse at t = 0) to ir.wav; without it ir.wav holds the
    /// echoes only, as the recordings' `direct_coupling` adds it.
    #[arg(long)]
    pub direct: bool,
    #[command(flatten)]
    pub acoustics: super::AcousticsArgs,
}

/// The `arrivals.json` document.
#[derive(Serialize)]
pub struct ArrivalsFile<'a> {
    /// Robot position in m.
    pub position_m: f64,
    /// Speed of sound in m/s.
    pub speed_of_sound_mps: f64,
    /// Sample rate of ir.wav in Hz.
    pub sample_rate_hz: u32,
    /// Route length in m.
    pub route_length_m: f64,
    /// The arrivals, sorted by delay.
    pub arrivals: &'a [Arrival],
}

/// A robot exactly at a node of its route is on no pipe: which side it hears from is a choice
/// the user makes, not one the program guesses.
fn refuse_on_a_node(net: &sim::network::Network, route: &sim::network::Route, x_m: f64) -> anyhow::Result<()> {
    let ends = route.legs.iter().map(|l| l.start_m).chain([route.length_m]);
    for (node, at) in route.nodes.iter().zip(ends) {
        if (x_m - at).abs() < 1e-9 {
            let id = &net.graph[*node].id;
            let sides: Vec<String> = [at - 0.001, at + 0.001]
                .into_iter()
                .filter(|x| (0.0..=route.length_m).contains(x))
                .map(|x| format!("--at {x:.3}"))
                .collect();
            anyhow::bail!("--at {x_m}: exactly at node `{id}`, which has no side; ask for one, e.g. {}", sides.join(" or "));
        }
    }
    Ok(())
}

/// Runs the command.
pub fn run(a: Args) -> anyhow::Result<()> {
    let sc = super::load_scenario(&a.network)?;
    let net = &sc.network;
    let route = super::pick_route(net, a.route.as_deref())?;
    let mut settings = sc.synthesis.clone().into_inner();
    if let Some(k) = a.max_order {
        anyhow::ensure!(k >= 1, "--max-order must be at least 1");
        settings.max_order = k;
    }
    a.acoustics.apply(&mut settings)?;
    let settings = settings.check(&net.source)?;
    localize::dataset::folder::check_output_folder(&a.out, a.force)?;
    let route_length_m = route.length_m;
    refuse_on_a_node(net, &route, a.at)?;
    let synth = Synthesizer::new(net, route, settings.clone());
    let ir = synth.impulse_response(a.at)?;
    super::ensure_dir(&a.out)?;
    let samples: Vec<f32> = ir.folded(if a.direct { 1.0 } else { 0.0 }).iter().map(|&v| v as f32).collect();
    write_wav_f32(&a.out.join("ir.wav"), &samples, settings.sample_rate_hz)?;
    let doc = ArrivalsFile {
        position_m: a.at,
        speed_of_sound_mps: net.medium.speed_of_sound_mps,
        sample_rate_hz: settings.sample_rate_hz,
        route_length_m,
        arrivals: &ir.arrivals,
    };
    write_json_atomic(&a.out.join("arrivals.json"), &doc)?;
    crate::plot::svg_and_png(&a.out.join("ir.svg"), |p| {
        crate::plot::ir::draw_single(ir.causal(), settings.sample_rate_hz, net.medium.speed_of_sound_mps, &ir.arrivals, p)
    })?;
    crate::say!(
        "{} arrivals at x = {} m ({} method); wrote {}/ir.wav, arrivals.json, ir.svg/.png",
        ir.arrivals.len(),
        a.at,
        if settings.method == sim::acoustics::settings::SynthesisMethod::Exact { "exact" } else { "paths" },
        a.out.display()
    );
    for arr in ir.arrivals.iter().filter(|x| x.amplitude.abs() > 0.02).take(12) {
        crate::say!(
            "  ξ = {:>7.3} m  A = {:>+7.4}  order {}  {:?}{}",
            arr.distance_m,
            arr.amplitude,
            arr.order,
            arr.kind,
            if arr.is_static { " (static)" } else { "" }
        );
    }
    Ok(())
}

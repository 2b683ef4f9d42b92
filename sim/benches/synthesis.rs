//! Benches of the simulator's hot paths: impulse-response synthesis (paths against order, and
//! the exact solver), recording synthesis, and whole surveys (recordings per second on all
//! cores, labels included, writing excluded) on the shipped lab and long_pipe layouts.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sim::acoustics::settings::SynthesisMethod;
use sim::acoustics::synthesizer::{LEAD_SAMPLES, Synthesizer};
use sim::robot::chirp::chirp;
use sim::robot::dataset::simulate_survey;
use sim::robot::recording::{Convolver, record};
use sim::scenario::Scenario;
use std::hint::black_box;

fn network(name: &str) -> Scenario {
    Scenario::from_file(format!("{}/../networks/{name}.toml", env!("CARGO_MANIFEST_DIR"))).expect("shipped layout")
}

fn impulse_responses(c: &mut Criterion) {
    let net = network("street");
    let mut settings = net.synthesis.clone().into_inner();
    settings.max_order = 4;
    let synth = Synthesizer::new(&net.network, net.network.default_route().expect("route"), settings.check("bench").expect("valid"));
    let mut g = c.benchmark_group("impulse_response");
    g.throughput(Throughput::Elements(1));
    let mut x = 1.0;
    g.bench_function("street_order4_one_core", |b| {
        b.iter(|| {
            x = if x > 40.0 { 1.0 } else { x + 0.37 };
            black_box(synth.impulse_response(x).expect("on route"))
        })
    });
    g.finish();
}

/// The trade-off between the two methods: time per 1 s impulse response of street.toml on one
/// core, for the path synthesizer against its maximum order and for the exact solver (whose
/// cost does not depend on the order).
fn methods(c: &mut Criterion) {
    let net = network("street");
    let route = net.network.default_route().expect("route");
    let mut g = c.benchmark_group("method_1s_street_one_core");
    g.sample_size(10);
    for order in [2, 4, 6] {
        let mut settings = net.synthesis.clone().into_inner();
        settings.duration_s = 1.0;
        settings.max_order = order;
        let synth = Synthesizer::new(&net.network, route.clone(), settings.check("bench").expect("valid"));
        g.bench_function(format!("paths_order{order}"), |b| b.iter(|| black_box(synth.impulse_response(17.3).expect("on route"))));
    }
    let mut settings = net.synthesis.clone().into_inner();
    settings.duration_s = 1.0;
    settings.method = SynthesisMethod::Exact;
    let synth = Synthesizer::new(&net.network, route, settings.check("bench").expect("valid"));
    g.bench_function("exact", |b| b.iter(|| black_box(synth.impulse_response(17.3).expect("on route"))));
    g.finish();
}

fn recordings(c: &mut Criterion) {
    let net = network("lab");
    let s = net.survey.clone();
    let mut synthesis = net.synthesis.clone().into_inner();
    synthesis.duration_s = s.recording_s - s.chirp.duration_s;
    let synth = Synthesizer::new(&net.network, net.network.default_route().expect("route"), synthesis.check("bench").expect("valid"));
    let conv = Convolver::new(&chirp(&s.chirp, s.sample_rate_hz), synth.n_samples() + LEAD_SAMPLES + 1);
    let positions: Vec<f64> = (0..64).map(|i| 0.5 + i as f64 * 0.41).collect();
    let mut g = c.benchmark_group("recording");
    g.throughput(Throughput::Elements(positions.len() as u64));
    g.bench_function("lab_64_recordings_all_cores", |b| {
        b.iter(|| {
            use rayon::prelude::*;
            let v: Vec<_> = positions
                .par_iter()
                .enumerate()
                .map(|(i, &x)| record(&conv, &synth.impulse_response(x).expect("on route").samples, LEAD_SAMPLES, &s, i))
                .collect();
            black_box(v)
        })
    });
    g.finish();
}

/// Whole surveys at the layouts' defaults (default order, 1.5 s recordings) with 0.1 m steps.
fn surveys(c: &mut Criterion) {
    let mut g = c.benchmark_group("survey_all_cores");
    g.sample_size(10);
    for name in ["lab", "long_pipe"] {
        let net = network(name);
        let route = net.network.default_route().expect("route");
        let mut s = net.survey.clone();
        s.step_m = 0.1;
        let n = simulate_survey(&net.network, route.clone(), net.synthesis.clone(), &s, &|_| {}).expect("survey").summary.recordings;
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(name, |b| {
            b.iter(|| black_box(simulate_survey(&net.network, route.clone(), net.synthesis.clone(), &s, &|_| {}).expect("survey")))
        });
    }
    g.finish();
}

criterion_group!(benches, impulse_responses, methods, recordings, surveys);
criterion_main!(benches);

//! The end-to-end benchmark's speed: 100 lab surveys simulated, detected and localized with
//! the five algorithms (x₀ only), against the floor of simulating the same surveys alone.
//! The target is at most 15 s for the 100 surveys on a 2-core machine.

use criterion::{Criterion, criterion_group, criterion_main};
use evaluation::bench::{BenchSettings, LayoutSource};
use evaluation::shard::Shard;
use localize::slam::Priors;
use sim::robot::dataset::simulate_survey;
use sim::robot::settings::SurveySettings;
use std::hint::black_box;

fn lab() -> std::path::PathBuf {
    concat!(env!("CARGO_MANIFEST_DIR"), "/../networks/lab.toml").into()
}

fn bench(c: &mut Criterion) {
    let b =
        BenchSettings { layouts: LayoutSource::Files(vec![lab()]), seeds: 100, priors: vec![Priors::Start], ..BenchSettings::default() }
            .check()
            .expect("valid settings");
    let layouts = b.layouts();
    let net = layouts[0].scenario.as_ref().expect("the lab layout loads");
    let mut g = c.benchmark_group("bench_100_lab_surveys");
    g.sample_size(10);
    g.bench_function("end_to_end", |it| it.iter(|| black_box(b.run(&layouts, Shard::WHOLE, false, &|_| {}))));
    g.bench_function("simulate_only", |it| {
        it.iter(|| {
            use rayon::prelude::*;
            let base = net.survey.clone();
            (1..=100u64).into_par_iter().for_each(|seed| {
                let s = SurveySettings { seed, ..base.clone() };
                let route = net.network.default_route().expect("route");
                black_box(simulate_survey(&net.network, route, net.synthesis.clone(), &s, &|_| {}).expect("simulates"));
            })
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

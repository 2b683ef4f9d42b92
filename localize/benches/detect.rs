//! Bench of the sensing front-end: recordings per second through detection.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use localize::sensing::{FrontEnd, FrontEndSettings};
use rayon::prelude::*;
use std::hint::black_box;

fn detect(c: &mut Criterion) {
    let fs = 16000.0;
    let chirp: Vec<f64> = (0..16000)
        .map(|i| {
            let t = i as f64 / fs;
            0.5 * (2.0 * std::f64::consts::PI * (100.0 * t + 1900.0 * t * t / 2.0)).sin()
        })
        .collect();
    // 1.5 s recordings: the chirp and a few echoes.
    let recordings: Vec<Vec<f64>> = (0..64)
        .map(|k| {
            let mut r = vec![0.0; 24000];
            for (d, a) in [(0usize, 1.0), (200 + k, -0.4), (900 + 3 * k, 0.3), (1500, 0.2)] {
                for (i, v) in chirp.iter().enumerate() {
                    r[i + d] += a * v;
                }
            }
            r
        })
        .collect();
    let fe = FrontEnd::new(FrontEndSettings::default(), &chirp, 24000, fs, 343.0, 27.6).expect("valid settings");
    let mut g = c.benchmark_group("detect");
    g.throughput(Throughput::Elements(recordings.len() as u64));
    g.bench_function("lab_64_recordings_all_cores", |b| {
        b.iter(|| black_box(recordings.par_iter().map(|r| fe.process("r", r)).collect::<Vec<_>>()))
    });
    g.finish();
}

criterion_group!(benches, detect);
criterion_main!(benches);

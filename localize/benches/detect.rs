//! Bench of the sensing front-end: recordings per second through detection, beside its floor
//! measured in the same run: the bare forward and inverse real FFT of the deconvolution's
//! length (40 000 points for a 1.5 s recording of a 1 s chirp at 16 kHz), on as many
//! recordings on all cores. Detection's time over the floor's is the ratio to report.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use localize::dsp::deconvolution::fast_len;
use localize::sensing::{CheckedFrontEnd, FrontEnd};
use rayon::prelude::*;
use realfft::RealFftPlanner;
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
    let mut g = c.benchmark_group("detect");
    g.throughput(Throughput::Elements(recordings.len() as u64));
    // The lab's 27.6 m route and long_pipe's 75 m: the range searched grows with the route.
    for (name, route_m) in [("lab", 27.6), ("long_pipe", 75.0)] {
        let fe = FrontEnd::new(CheckedFrontEnd::default(), &chirp, 24000, fs, 343.0, route_m).expect("valid settings");
        g.bench_function(format!("{name}_64_recordings_all_cores"), |b| {
            b.iter(|| black_box(recordings.par_iter().map(|r| fe.process("r", r)).collect::<Vec<_>>()))
        });
    }
    let n = fast_len(24000 + chirp.len());
    let mut planner = RealFftPlanner::<f64>::new();
    let (fwd, inv) = (planner.plan_fft_forward(n), planner.plan_fft_inverse(n));
    g.bench_function(format!("floor_fft_pair_{n}_64_recordings_all_cores"), |b| {
        b.iter(|| {
            recordings.par_iter().for_each_init(
                || {
                    let scratch = fwd.get_scratch_len().max(inv.get_scratch_len());
                    (fwd.make_input_vec(), fwd.make_output_vec(), vec![Default::default(); scratch])
                },
                |(x, spec, scratch), r| {
                    x[..r.len()].copy_from_slice(r);
                    x[r.len()..].fill(0.0);
                    fwd.process_with_scratch(x, spec, scratch).expect("plan sizes");
                    spec[0].im = 0.0;
                    if let Some(last) = spec.last_mut() {
                        last.im = 0.0;
                    }
                    inv.process_with_scratch(spec, x, scratch).expect("plan sizes");
                    black_box(&x[0]);
                },
            )
        })
    });
    g.finish();
}

criterion_group!(benches, detect);
criterion_main!(benches);

//! Bench of localization time against the number of poses T = 30, 300, 3000, on a long route
//! with a lateral about every 12 m, echoes from the measurement model within 75 m (σz = 0.1 m,
//! up to 4 false positives and 1 missing echo per pose) and σu = 0.5 m. Before timing, each
//! algorithm's accuracy on each survey is printed once: the error rate (share of poses off by
//! more than 0.5 m), the median error, the shares of errors within 1σ and 2σ, and the time of
//! that one run (`cargo bench -p echopipe-localize --bench localize -- none` prints only these).
//!
//! And the worst case: every pose hears as many echoes as the localizer keeps
//! (`MAX_ECHOES_PER_POSE`), all of them clutter uniform over 75 m, and σu = 50 m makes every
//! correlation window span the whole range; T = 15 and 60 show the time growing linearly.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use localize::measurement_model::PipeMap;
use localize::slam::metrics::{metrics, within_sigmas};
use localize::slam::{Algorithm, Input, Localizer, MAX_ECHOES_PER_POSE};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::hint::black_box;

const RANGE_M: f64 = 75.0;

/// The survey of `poses` poses and the true positions.
fn scenario(poses: usize) -> (Input, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let length = poses as f64 * 2.5 + 1.0;
    let map = PipeMap::laterals_every_8_to_16_m(length, || rng.random::<f64>());
    let z = Normal::new(0.0, 0.1).expect("valid σ");
    let u = Normal::new(0.0, 0.5).expect("valid σ");
    let positions: Vec<f64> = (0..poses).map(|t| 0.5 + 2.5 * t as f64 + rng.random::<f64>() * 0.4 - 0.2).collect();
    let echoes = positions
        .iter()
        .map(|&p| {
            let mut e: Vec<f64> = map
                .near(p, RANGE_M)
                .expected(p, true)
                .into_iter()
                .filter(|&d| d <= RANGE_M)
                .map(|d| (d + z.sample(&mut rng)).abs())
                .collect();
            if !e.is_empty() {
                let k = rng.random_range(0..e.len());
                e.swap_remove(k);
            }
            for _ in 0..rng.random_range(0..=4) {
                e.push(rng.random::<f64>() * RANGE_M);
            }
            e
        })
        .collect();
    let odometry = positions.windows(2).map(|w| w[1] - w[0] + u.sample(&mut rng)).collect();
    (Input::without_amplitudes(echoes, odometry, 0.1, 0.5, positions[0], None, RANGE_M), positions)
}

/// Prints how far `alg`'s estimate lies from the truth, by the benchmark's metrics.
fn accuracy(loc: &Localizer, input: &Input, truth: &[f64], alg: Algorithm) {
    let start = std::time::Instant::now();
    let est = loc.localize(input, alg, None).expect("valid input");
    let seconds = start.elapsed().as_secs_f64();
    let m = metrics(&est.x, truth);
    let within = |k: f64| within_sigmas(&est.x, &est.sigma, truth, k);
    eprintln!(
        "{} T = {}: error rate {:.3}, median error {:.3} m, within 1σ / 2σ {:.2} / {:.2} ({seconds:.2} s once)",
        alg.name(),
        truth.len(),
        m.error_rate,
        m.median_error_m,
        within(1.0),
        within(2.0)
    );
}

fn bench(c: &mut Criterion) {
    let loc = Localizer::default();
    for alg in [Algorithm::EchoSlam, Algorithm::Advanced] {
        let mut g = c.benchmark_group(format!("localize_{}", alg.name()));
        g.sample_size(10);
        for poses in [30usize, 300, 3000] {
            let (input, truth) = scenario(poses);
            accuracy(&loc, &input, &truth, alg);
            g.bench_with_input(BenchmarkId::from_parameter(poses), &input, |b, inp| {
                b.iter(|| black_box(loc.localize(inp, alg, None).expect("valid input")))
            });
        }
        g.finish();
    }
}

fn worst_case(poses: usize) -> Input {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let echoes = (0..poses).map(|_| (0..MAX_ECHOES_PER_POSE).map(|_| rng.random::<f64>() * RANGE_M).collect()).collect();
    Input::without_amplitudes(echoes, vec![2.5; poses - 1], 0.1, 50.0, 0.5, None, RANGE_M)
}

fn bench_worst(c: &mut Criterion) {
    let loc = Localizer::default();
    for alg in [Algorithm::EchoSlam, Algorithm::Advanced, Algorithm::Simple] {
        let mut g = c.benchmark_group(format!("worst_{}", alg.name()));
        g.sample_size(10);
        for poses in [15usize, 60] {
            let input = worst_case(poses);
            g.bench_with_input(BenchmarkId::from_parameter(poses), &input, |b, inp| {
                b.iter(|| black_box(loc.localize(inp, alg, None).expect("valid input")))
            });
        }
        g.finish();
    }
}

criterion_group!(benches, bench, bench_worst);
criterion_main!(benches);

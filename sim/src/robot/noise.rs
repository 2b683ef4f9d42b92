//! Background noise of a chosen colour, and the robot's motor hum.

use super::settings::NoiseColour;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use realfft::RealFftPlanner;
use std::f64::consts::PI;

/// `n` samples of zero-mean noise of the given colour (unit-free; scale it afterwards), into
/// `out` (its buffer reused).
/// Pink and brown noise are white noise shaped in the frequency domain by 1/√f and 1/f in
/// amplitude, with DC removed, so their spectra follow the law exactly in expectation.
pub fn coloured_noise(out: &mut Vec<f64>, n: usize, colour: NoiseColour, rng: &mut ChaCha8Rng) {
    out.clear();
    out.extend((0..n).map(|_| -> f64 { StandardNormal.sample(&mut *rng) }));
    if colour != NoiseColour::White && n >= 4 {
        let shaped = shape(out, colour);
        out.clear();
        out.extend_from_slice(&shaped);
    }
}

/// White noise `x` shaped to `colour` (pink or brown) in the frequency domain.
fn shape(x: &mut [f64], colour: NoiseColour) -> Vec<f64> {
    let n = x.len();
    let mut planner = RealFftPlanner::<f64>::new();
    let fwd = planner.plan_fft_forward(n);
    let inv = planner.plan_fft_inverse(n);
    let mut spec = fwd.make_output_vec();
    if fwd.process(x, &mut spec).is_err() {
        return vec![0.0; n];
    }
    spec[0] = 0.0.into();
    let last = spec.len() - 1;
    for (k, v) in spec.iter_mut().enumerate().skip(1) {
        let g = match colour {
            NoiseColour::Pink => 1.0 / (k as f64).sqrt(),
            _ => 1.0 / k as f64,
        };
        *v *= g;
    }
    if n.is_multiple_of(2) {
        spec[last].im = 0.0;
    }
    let mut out = inv.make_output_vec();
    if inv.process(&mut spec, &mut out).is_err() {
        return vec![0.0; n];
    }
    out
}

/// Motor hum: `harmonics` sinusoids at k·f₀ with amplitudes 1/k and random phases. Each
/// harmonic is a phasor turned by e^{jkω₀/fs} per sample and set exactly from its phase every
/// `HUM_RESYNC` samples, so the rounding of the rotation stays below 1e-13 at a cost of one
/// complex multiply per harmonic and sample instead of a sine. Written into `out` (its buffer
/// reused).
pub fn hum(out: &mut Vec<f64>, n: usize, fundamental_hz: f64, harmonics: u32, sample_rate_hz: f64, rng: &mut ChaCha8Rng) {
    let phases: Vec<f64> = (0..harmonics).map(|_| rng.random::<f64>() * 2.0 * PI).collect();
    out.clear();
    out.resize(n, 0.0);
    for (k, p) in phases.iter().enumerate() {
        let (h, gain) = ((k + 1) as f64, 1.0 / (k + 1) as f64);
        let w = 2.0 * PI * h * fundamental_hz / sample_rate_hz;
        let (step_im, step_re) = w.sin_cos();
        for (block, chunk) in out.chunks_mut(HUM_RESYNC).enumerate() {
            let (mut im, mut re) = (w * (block * HUM_RESYNC) as f64 + p).sin_cos();
            for v in chunk {
                *v += gain * im;
                (re, im) = (re * step_re - im * step_im, re * step_im + im * step_re);
            }
        }
    }
}

/// Samples between exact resynchronisations of a hum phasor.
const HUM_RESYNC: usize = 512;

/// Mean power.
pub fn power(x: &[f64]) -> f64 {
    if x.is_empty() { 0.0 } else { x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Spectral slope: brown noise has ~4× the power of pink noise per octave ratio below.
    /// The rotated phasors are the sines they stand for.
    #[test]
    fn hum_is_its_sum_of_harmonics() {
        let (n, f0, k, fs) = (5000, 120.0, 3, 16000.0);
        let mut h = Vec::new();
        hum(&mut h, n, f0, k, fs, &mut ChaCha8Rng::seed_from_u64(3));
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let phases: Vec<f64> = (0..k).map(|_| rng.random::<f64>() * 2.0 * PI).collect();
        for (i, v) in h.iter().enumerate() {
            let t = i as f64 / fs;
            let want: f64 = phases.iter().enumerate().map(|(m, p)| ((m + 1) as f64 * 2.0 * PI * f0 * t + p).sin() / (m + 1) as f64).sum();
            assert!((v - want).abs() < 1e-12, "sample {i}: {v} vs {want}");
        }
    }

    #[test]
    fn colours_have_the_right_spectral_slope() {
        let n = 1 << 16;
        for (colour, slope) in [(NoiseColour::White, 0.0), (NoiseColour::Pink, -1.0), (NoiseColour::Brown, -2.0)] {
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            let mut x = Vec::new();
            coloured_noise(&mut x, n, colour, &mut rng);
            let mut planner = RealFftPlanner::<f64>::new();
            let fwd = planner.plan_fft_forward(n);
            let mut spec = fwd.make_output_vec();
            fwd.process(&mut x, &mut spec).unwrap();
            let band = |lo: usize| spec[lo..2 * lo].iter().map(|c| c.norm_sqr()).sum::<f64>() / lo as f64;
            // Power per bin in [k, 2k) against [8k, 16k): ratio 8^slope.
            let ratio = (band(8000) / band(1000)).log2() / 3.0;
            assert!((ratio - slope).abs() < 0.1, "{colour:?}: slope {ratio}");
        }
    }
}

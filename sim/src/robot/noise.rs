//! Background noise of a chosen colour, and the robot's motor hum.

use super::settings::NoiseColour;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use realfft::RealFftPlanner;
use std::f64::consts::PI;

/// `n` samples of zero-mean noise of the given colour (unit-free; scale it afterwards).
/// Pink and brown noise are white noise shaped in the frequency domain by 1/√f and 1/f in
/// amplitude, with DC removed, so their spectra follow the law exactly in expectation.
pub fn coloured_noise(n: usize, colour: NoiseColour, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let mut x: Vec<f64> = (0..n).map(|_| StandardNormal.sample(rng)).collect();
    if colour == NoiseColour::White || n < 4 {
        return x;
    }
    let mut planner = RealFftPlanner::<f64>::new();
    let fwd = planner.plan_fft_forward(n);
    let inv = planner.plan_fft_inverse(n);
    let mut spec = fwd.make_output_vec();
    if fwd.process(&mut x, &mut spec).is_err() {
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

/// Motor hum: `harmonics` sinusoids at k·f₀ with amplitudes 1/k and random phases.
pub fn hum(n: usize, fundamental_hz: f64, harmonics: u32, sample_rate_hz: f64, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let phases: Vec<f64> = (0..harmonics).map(|_| rng.random::<f64>() * 2.0 * PI).collect();
    (0..n)
        .map(|i| {
            let t = i as f64 / sample_rate_hz;
            phases.iter().enumerate().map(|(k, p)| ((k + 1) as f64 * 2.0 * PI * fundamental_hz * t + p).sin() / (k + 1) as f64).sum()
        })
        .collect()
}

/// Mean power.
pub fn power(x: &[f64]) -> f64 {
    if x.is_empty() { 0.0 } else { x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Spectral slope: brown noise has ~4× the power of pink noise per octave ratio below.
    #[test]
    fn colours_have_the_right_spectral_slope() {
        let n = 1 << 16;
        for (colour, slope) in [(NoiseColour::White, 0.0), (NoiseColour::Pink, -1.0), (NoiseColour::Brown, -2.0)] {
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            let mut x = coloured_noise(n, colour, &mut rng);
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

//! Recordings: r = s ∗ (d·δ + h_x) + noise, by FFT convolution with plans reused.

use super::noise::{coloured_noise, hum, power};
use super::settings::SurveySettings;
use localize::dsp::spectral_filter::SpectralFilter;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::cell::RefCell;

thread_local! {
    /// One thread's noise buffer, reused from recording to recording (see `SpectralFilter`).
    static NOISE: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// Convolves impulse responses with one fixed signal (the chirp): a spectral filter whose
/// kernel is the signal, with a power-of-two FFT long enough for linear convolution.
#[derive(Debug)]
pub struct Convolver {
    filter: SpectralFilter,
}

impl Convolver {
    /// Prepares linear convolution of `signal` with responses up to `max_ir_len` samples.
    pub fn new(signal: &[f64], max_ir_len: usize) -> Self {
        let n_fft = (signal.len() + max_ir_len).next_power_of_two();
        Self { filter: SpectralFilter::new(n_fft, n_fft - signal.len(), signal, <[_]>::to_vec) }
    }

    /// The first `out_len` samples of signal ∗ ir (linear, not circular: the FFT is long enough).
    pub fn convolve(&self, ir: &[f64], out_len: usize) -> Vec<f64> {
        self.filter.apply(ir, out_len)
    }
}

/// One recording before the recorder's gain: the clean part and the noises, and the clean
/// signal power that the SNR refers to.
#[derive(Debug, Clone)]
pub struct RawRecording {
    /// s ∗ (d·δ + h) + noise + hum.
    pub samples: Vec<f64>,
    /// Mean power of s ∗ (d·δ + h).
    pub signal_power: f64,
    /// Mean power of the background noise that was added.
    pub noise_power: f64,
}

/// Synthesizes recording `index` from the echo response `ir` (without direct sound), whose
/// first `lead` samples are negative time (`ImpulseResponse::samples`): the recording starts
/// at t = 0, with the pre-ringing of the earliest echoes convolved in. Noise is drawn from the
/// per-recording stream (seed, index), so the result does not depend on which thread makes it
/// or in which order.
pub fn record(conv: &Convolver, ir: &[f64], lead: usize, s: &SurveySettings, index: usize) -> RawRecording {
    let n = (s.recording_s * s.sample_rate_hz as f64).round() as usize;
    let mut h = ir.to_vec();
    h.resize(h.len().max(lead + 1), 0.0);
    h[lead] += s.direct_coupling;
    let clean = conv.convolve(&h, n + lead).split_off(lead);
    let signal_power = power(&clean);
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    rng.set_stream(super::trajectory::RECORDING_STREAM + index as u64);
    NOISE.with_borrow_mut(|noise| {
        coloured_noise(noise, n, s.noise, &mut rng);
        let noise_power = power(noise);
        let noise_gain = (signal_power / 10f64.powf(s.snr_db / 10.0) / noise_power.max(1e-300)).sqrt();
        let mut samples = clean;
        for (c, w) in samples.iter_mut().zip(noise.iter()) {
            *c += noise_gain * w;
        }
        if s.hum_harmonics > 0 {
            hum(noise, n, s.hum_hz, s.hum_harmonics, s.sample_rate_hz as f64, &mut rng);
            let g = (signal_power * 10f64.powf(s.hum_db / 10.0) / power(noise).max(1e-300)).sqrt();
            for (x, v) in samples.iter_mut().zip(noise.iter()) {
                *x += g * v;
            }
        }
        RawRecording { samples, signal_power, noise_power: noise_gain * noise_gain * noise_power }
    })
}

//! Recordings: r = s ∗ (d·δ + h_x) + noise, by FFT convolution with plans reused.

use super::noise::{coloured_noise, hum, power};
use super::settings::SurveySettings;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex64;
use std::sync::Arc;

/// Convolves impulse responses with one fixed signal (the chirp). The chirp's spectrum and
/// both FFT plans are computed once; `convolve` allocates only its buffers.
pub struct Convolver {
    n_fft: usize,
    signal_len: usize,
    signal_spectrum: Vec<Complex64>,
    fwd: Arc<dyn RealToComplex<f64>>,
    inv: Arc<dyn ComplexToReal<f64>>,
}

impl std::fmt::Debug for Convolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Convolver")
            .field("n_fft", &self.n_fft)
            .finish()
    }
}

impl Convolver {
    /// Prepares linear convolution of `signal` with responses up to `max_ir_len` samples.
    pub fn new(signal: &[f64], max_ir_len: usize) -> Self {
        let n_fft = (signal.len() + max_ir_len).next_power_of_two();
        let mut planner = RealFftPlanner::<f64>::new();
        let fwd = planner.plan_fft_forward(n_fft);
        let inv = planner.plan_fft_inverse(n_fft);
        let mut buf = vec![0.0; n_fft];
        buf[..signal.len()].copy_from_slice(signal);
        let mut signal_spectrum = fwd.make_output_vec();
        fwd.process(&mut buf, &mut signal_spectrum)
            .expect("buffer sizes come from the plan");
        Self {
            n_fft,
            signal_len: signal.len(),
            signal_spectrum,
            fwd,
            inv,
        }
    }

    /// The first `out_len` samples of signal ∗ ir (linear, not circular: the FFT is long enough).
    pub fn convolve(&self, ir: &[f64], out_len: usize) -> Vec<f64> {
        let mut buf = vec![0.0; self.n_fft];
        let n = ir.len().min(self.n_fft - self.signal_len);
        buf[..n].copy_from_slice(&ir[..n]);
        let mut spec = self.fwd.make_output_vec();
        self.fwd
            .process(&mut buf, &mut spec)
            .expect("buffer sizes come from the plan");
        for (a, b) in spec.iter_mut().zip(&self.signal_spectrum) {
            *a *= b / self.n_fft as f64;
        }
        self.inv
            .process(&mut spec, &mut buf)
            .expect("buffer sizes come from the plan");
        buf.truncate(out_len.min(self.n_fft));
        buf.resize(out_len, 0.0);
        buf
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

/// Synthesizes recording `index` from the impulse response `ir` (without direct sound).
/// Noise is drawn from the per-recording stream (seed, index), so the result does not depend
/// on which thread makes it or in which order.
pub fn record(conv: &Convolver, ir: &[f64], s: &SurveySettings, index: usize) -> RawRecording {
    let n = (s.recording_s * s.sample_rate_hz as f64).round() as usize;
    let mut h = ir.to_vec();
    if h.is_empty() {
        h.push(0.0);
    }
    h[0] += s.direct_coupling;
    let clean = conv.convolve(&h, n);
    let signal_power = power(&clean);
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    rng.set_stream(super::trajectory::RECORDING_STREAM + index as u64);
    let noise = coloured_noise(n, s.noise, &mut rng);
    let noise_gain =
        (signal_power / 10f64.powf(s.snr_db / 10.0) / power(&noise).max(1e-300)).sqrt();
    let mut samples: Vec<f64> = clean
        .iter()
        .zip(&noise)
        .map(|(c, w)| c + noise_gain * w)
        .collect();
    if s.hum_harmonics > 0 {
        let m = hum(
            n,
            s.hum_hz,
            s.hum_harmonics,
            s.sample_rate_hz as f64,
            &mut rng,
        );
        let g = (signal_power * 10f64.powf(s.hum_db / 10.0) / power(&m).max(1e-300)).sqrt();
        for (x, v) in samples.iter_mut().zip(&m) {
            *x += g * v;
        }
    }
    RawRecording {
        samples,
        signal_power,
        noise_power: noise_gain * noise_gain * power(&noise),
    }
}

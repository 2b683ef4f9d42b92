//! Rendering paths into a sampled impulse response, with band-limited fractional delays.
//!
//! Each path p contributes A_p(f)·e^{−j2πfτ_p}: A_p is the product of its scattering entries
//! and its pipe-loss filter, τ_p its delay. The renderer evaluates A_p on a short frequency
//! grid of `kernel_len` points (default 256, 62.5 Hz spacing at 16 kHz), multiplies in the
//! fractional part of the delay, transforms to a `kernel_len`-tap kernel centred in its
//! window, tapers it with a Blackman window centred on the true delay, and adds it at the
//! integer part of the delay. For a frequency-flat path this is the classic windowed-sinc
//! fractional delay; for a frequency-dependent one, a windowed FIR of the element responses.
//!
//! Approximations (documented, and bounded by the tests): A_p is interpolated between every
//! fourth grid bin (so element responses longer than kernel_len/4 samples alias); the kernel
//! truncates responses
//! longer than `kernel_len` samples (a blockage's internal ringing, the slow tail of the
//! √f wall loss, which lies mostly below the 400 Hz band edge), and the window smooths A_p
//! over about four grid bins. The exact frequency-domain solver is the reference.
//!
//! The largest of these errors: a segment (a blockage) is referenced at its centre, so its
//! faces' echoes sit l/c off the kernel's centre (14 samples for 0.3 m at 16 kHz), where the
//! window and the coarse interpolation weaken them: a 0.3 m blockage's faces render 12–20 %
//! weak in band (the exact solver: within 3 %), and a path reflecting at it twice, whose echo
//! sits two faces off, under half. Rendering each face's echo as its own centred kernel is
//! the fix (not yet made).

use super::attenuation::loss_per_unit_length;
use super::graph::AcousticGraph;
use super::paths::Path;
use realfft::{ComplexToReal, RealFftPlanner};
use rustfft::num_complex::Complex64;
use std::f64::consts::PI;
use std::sync::Arc;

/// Default kernel length in samples.
pub const DEFAULT_KERNEL_LEN: usize = 256;

/// The smooth part of a path's response (losses and element responses) is evaluated on every
/// `COARSE`-th bin of the kernel grid and interpolated linearly between: it varies little
/// over 4 × 62.5 Hz, and this divides the cost of rendering by about four.
const COARSE: usize = 4;

/// A renderer for one acoustic graph at one sample rate. Holds the FFT plan and every
/// frequency-dependent scattering entry evaluated on the kernel grid, so rendering allocates
/// only its output.
pub struct Renderer {
    sample_rate_hz: f64,
    kernel_len: usize,
    speed_of_sound_mps: f64,
    plan: Arc<dyn ComplexToReal<f64>>,
    loss_k: Vec<f64>,
    window_cos: Vec<(f64, f64)>,
    /// `responses[v][i * ports + j][bin]` for vertices with frequency-dependent entries.
    responses: Vec<Option<(usize, Vec<Vec<Complex64>>)>>,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer").field("sample_rate_hz", &self.sample_rate_hz).field("kernel_len", &self.kernel_len).finish()
    }
}

impl Renderer {
    /// Prepares rendering of `graph` at `sample_rate_hz` with `kernel_len`-tap kernels
    /// (a power of two ≥ 32).
    pub fn new(graph: &AcousticGraph, sample_rate_hz: f64, kernel_len: usize) -> Self {
        let c = graph.speed_of_sound_mps;
        let bins = kernel_len / 2 + 1;
        let freq = |m: usize| m as f64 * sample_rate_hz / kernel_len as f64;
        let responses = graph
            .vertices
            .iter()
            .map(|v| {
                if v.scatter.is_constant() {
                    return None;
                }
                let n = v.scatter.ports();
                Some((n, (0..n * n).map(|k| (0..bins).map(|m| v.scatter.response(k / n, k % n, freq(m), c)).collect()).collect()))
            })
            .collect();
        let window_cos = (0..kernel_len).map(|n| {
            let t = 2.0 * PI * n as f64 / kernel_len as f64;
            (t.cos(), t.sin())
        });
        Self {
            sample_rate_hz,
            kernel_len,
            speed_of_sound_mps: c,
            plan: RealFftPlanner::<f64>::new().plan_fft_inverse(kernel_len),
            loss_k: (0..bins).map(|m| loss_per_unit_length(freq(m), c)).collect(),
            window_cos: window_cos.collect(),
            responses,
        }
    }

    /// Delay of a path in s.
    pub fn delay_s(&self, path: &Path) -> f64 {
        path.length_m / self.speed_of_sound_mps + path.bulk_delay_s
    }

    /// Renders `paths` into an impulse response of `n_samples` samples.
    pub fn render(&self, paths: &[Path], n_samples: usize) -> Vec<f64> {
        let mut out = vec![0.0; n_samples];
        let m_len = self.kernel_len;
        let half = m_len / 2;
        let bins = m_len / 2 + 1;
        let mut spectrum = vec![Complex64::new(0.0, 0.0); bins];
        let mut kernel = vec![0.0; m_len];
        let mut scratch = self.plan.make_scratch_vec();
        for p in paths {
            let tau = self.delay_s(p) * self.sample_rate_hz;
            let n0 = tau.floor();
            let frac = tau - n0;
            let start = n0 as i64 - half as i64;
            if start >= n_samples as i64 || start + (m_len as i64) <= 0 {
                continue;
            }
            // e^{−j2π f_m (frac + half)/fs} by recurrence.
            let step = Complex64::from_polar(1.0, -2.0 * PI * (frac + half as f64) / m_len as f64);
            let mut phase = Complex64::new(1.0, 0.0);
            // The smooth part A_p(f) on every COARSE-th bin, linearly interpolated between.
            let smooth = |m: usize| {
                let a = p.loss_length * self.loss_k[m];
                let mut v = Complex64::from_polar(p.constant_gain * (-a).exp(), -a);
                for &(vx, i, j) in &p.factors {
                    if let Some((n, r)) = &self.responses[vx as usize] {
                        v *= r[i as usize * n + j as usize][m];
                    }
                }
                v
            };
            let mut lo = smooth(0);
            for m0 in (0..bins - 1).step_by(COARSE) {
                let m1 = (m0 + COARSE).min(bins - 1);
                let hi = smooth(m1);
                for m in m0..m1 {
                    let t = (m - m0) as f64 / (m1 - m0) as f64;
                    spectrum[m] = (lo + (hi - lo) * t) * phase;
                    phase *= step;
                }
                lo = hi;
            }
            spectrum[0].im = 0.0;
            spectrum[bins - 1] = Complex64::new(0.0, 0.0);
            if self.plan.process_with_scratch(&mut spectrum, &mut kernel, &mut scratch).is_err() {
                continue;
            }
            // Blackman window centred on the true delay: w(t), t = n − frac ∈ [0, M].
            let (cf, sf) = ((2.0 * PI * frac / m_len as f64).cos(), (2.0 * PI * frac / m_len as f64).sin());
            for (n, k) in kernel.iter().enumerate() {
                let idx = start + n as i64;
                if idx < 0 || idx >= n_samples as i64 {
                    continue;
                }
                let t = n as f64 - frac;
                if t <= 0.0 {
                    continue;
                }
                let (c1, s1) = self.window_cos[n];
                let cos1 = c1 * cf + s1 * sf; // cos(2π(n − frac)/M)
                let cos2 = 2.0 * cos1 * cos1 - 1.0;
                let w = 0.42 - 0.5 * cos1 + 0.08 * cos2;
                out[idx as usize] += k / m_len as f64 * w;
            }
        }
        out
    }
}

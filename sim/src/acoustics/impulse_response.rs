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
//! truncates responses longer than `kernel_len` samples (the slow tail of the √f wall loss,
//! which lies mostly below the 400 Hz band edge), and the window smooths A_p over about four
//! grid bins. The exact frequency-domain solver is the reference; an isolated echo matches its
//! closed form within 0.2 % in band (`sim/tests/impulse_response.rs`).
//!
//! A path that reflects at a segment (a blockage, a joint's lip) is rendered as one
//! frequency-flat kernel per echo of the segment's faces ([`face_terms`]): the near face's r,
//! l/c early, and the far face's −(1 − r²)·r^{2n+1}, (2n + 1)·l/c late, down to the path
//! search's amplitude floor. Each kernel is centred on its own echo, so neither the window nor
//! the coarse interpolation weakens it (one kernel at the segment's centre rendered a 0.3 m
//! blockage's faces 12–20 % weak in band). The labels are the same terms.

use super::attenuation::WallLoss;
use super::graph::AcousticGraph;
use super::paths::Path;
use super::scattering::{Scatter, segment_face_series};
use realfft::{ComplexToReal, RealFftPlanner};
use rustfft::num_complex::Complex64;
use std::f64::consts::PI;
use std::sync::Arc;

/// Default kernel length in samples.
pub const DEFAULT_KERNEL_LEN: usize = 256;

/// Most segment reflections of one path rendered (and labelled) face by face; any further
/// ones are rendered whole, at the segment's centre.
pub const MAX_FACE_SPLITS: usize = 4;

/// Most face-by-face kernels of one path (its strongest terms are kept).
pub const MAX_FACE_TERMS: usize = 64;

/// The face-by-face echoes of path `p` (see the module doc): the indices into `p.factors` of
/// its first [`MAX_FACE_SPLITS`] reflections at segments whose faces lie at least
/// `min_offset_s` from their centre, and (delay shift in s from the path's
/// centre-referenced delay, amplitude factor replacing those reflections) for every
/// combination of their faces' echoes whose amplitude with the path's constant gain is at least
/// `floor`, the strongest [`MAX_FACE_TERMS`]. A path with no segment reflection: no index and
/// the one term (0, 1).
pub fn face_terms(graph: &AcousticGraph, p: &Path, floor: f64, min_offset_s: f64) -> (Vec<usize>, Vec<(f64, f64)>) {
    let c = graph.medium.speed_of_sound_mps;
    let gain = p.constant_gain.abs().max(f64::MIN_POSITIVE);
    let mut split = Vec::new();
    let mut terms = vec![(0.0, 1.0)];
    for (k, &(v, i, j)) in p.factors.iter().enumerate() {
        let Scatter::Segment { area_ratio, length_m } = graph.vertices[v as usize].scatter else { continue };
        if i != j || split.len() == MAX_FACE_SPLITS || length_m / c < min_offset_s {
            continue;
        }
        split.push(k);
        let series = segment_face_series(area_ratio, length_m, c, floor / gain, MAX_FACE_TERMS);
        let mut next: Vec<(f64, f64)> = terms
            .iter()
            .flat_map(|&(t0, a0)| series.iter().map(move |&(t, a)| (t0 + t, a0 * a)))
            .filter(|&(_, a)| (a * gain).abs() >= floor)
            .collect();
        next.sort_by(|x, y| y.1.abs().total_cmp(&x.1.abs()).then(x.0.total_cmp(&y.0)));
        next.truncate(MAX_FACE_TERMS);
        terms = next;
    }
    (split, terms)
}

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
    wall_loss: WallLoss,
    /// √(jω) on every bin of the kernel grid, for the wall loss.
    root_jw: Vec<Complex64>,
    window_cos: Vec<(f64, f64)>,
    /// `responses[v][i * ports + j][bin]` for vertices with frequency-dependent entries.
    responses: Vec<Option<(usize, Vec<Vec<Complex64>>)>>,
    /// Face echoes weaker than this are not rendered (the path search's floor).
    amplitude_floor: f64,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer").field("sample_rate_hz", &self.sample_rate_hz).field("kernel_len", &self.kernel_len).finish()
    }
}

impl Renderer {
    /// Prepares rendering of `graph` at `sample_rate_hz` with `kernel_len`-tap kernels
    /// (a power of two ≥ 32); segments' face echoes weaker than `amplitude_floor` are dropped.
    pub fn new(graph: &AcousticGraph, sample_rate_hz: f64, kernel_len: usize, amplitude_floor: f64) -> Self {
        let c = graph.medium.speed_of_sound_mps;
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
            wall_loss: graph.wall_loss,
            root_jw: (0..bins).map(|m| Complex64::new(0.0, 2.0 * PI * freq(m)).sqrt()).collect(),
            window_cos: window_cos.collect(),
            responses,
            amplitude_floor,
        }
    }

    /// Delay of a path in s.
    pub fn delay_s(&self, path: &Path) -> f64 {
        path.length_m / self.speed_of_sound_mps + path.bulk_delay_s
    }

    /// Renders `paths` of `graph` (the graph the renderer was made for) into an impulse
    /// response of `lead` samples of negative time followed by `n_samples` from t = 0 (the
    /// kernels' taps before an early echo are kept there, as in the exact solver).
    pub fn render(&self, graph: &AcousticGraph, paths: &[Path], n_samples: usize, lead: usize) -> Vec<f64> {
        let mut out = vec![0.0; lead + n_samples];
        let mut buffers = Buffers {
            spectrum: vec![Complex64::new(0.0, 0.0); self.kernel_len / 2 + 1],
            kernel: vec![0.0; self.kernel_len],
            scratch: self.plan.make_scratch_vec(),
        };
        for p in paths {
            // Faces within a sample of the centre (a joint's 2 cm lip) render as one kernel:
            // the coarse interpolation of their phase slope then errs by under 0.2 %.
            let (split, terms) = face_terms(graph, p, self.amplitude_floor, 1.0 / self.sample_rate_hz);
            let tau = self.delay_s(p) * self.sample_rate_hz + lead as f64;
            for (shift, factor) in terms {
                self.add_kernel(p, tau + shift * self.sample_rate_hz, factor, &split, &mut buffers, &mut out);
            }
        }
        out
    }

    /// Adds one kernel of path `p` at delay `tau` samples, with its factors at `split` (segment
    /// reflections rendered face by face) replaced by the frequency-flat `factor`.
    fn add_kernel(&self, p: &Path, tau: f64, factor: f64, split: &[usize], buf: &mut Buffers, out: &mut [f64]) {
        let n_samples = out.len();
        let m_len = self.kernel_len;
        let half = m_len / 2;
        let bins = m_len / 2 + 1;
        let n0 = tau.floor();
        let frac = tau - n0;
        let start = n0 as i64 - half as i64;
        if start >= n_samples as i64 || start + (m_len as i64) <= 0 {
            return;
        }
        // e^{−j2π f_m (frac + half)/fs} by recurrence.
        let step = Complex64::from_polar(1.0, -2.0 * PI * (frac + half as f64) / m_len as f64);
        let mut phase = Complex64::new(1.0, 0.0);
        // The smooth part A_p(f) on every COARSE-th bin, linearly interpolated between.
        let smooth = |m: usize| {
            let mut v = (-self.wall_loss.exponent(p.loss_length, self.root_jw[m])).exp() * (factor * p.constant_gain);
            for (k, &(vx, i, j)) in p.factors.iter().enumerate() {
                if let (false, Some((n, r))) = (split.contains(&k), &self.responses[vx as usize]) {
                    v *= r[i as usize * n + j as usize][m];
                }
            }
            v
        };
        let spectrum = &mut buf.spectrum;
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
        if self.plan.process_with_scratch(spectrum, &mut buf.kernel, &mut buf.scratch).is_err() {
            return;
        }
        // Blackman window centred on the true delay: w(t), t = n − frac ∈ [0, M].
        let (cf, sf) = ((2.0 * PI * frac / m_len as f64).cos(), (2.0 * PI * frac / m_len as f64).sin());
        // Taps inside the output; tap 0 sits at t = −frac ≤ 0, outside the window.
        let lo = (-start).max(1) as usize;
        let hi = (n_samples as i64 - start).min(m_len as i64) as usize;
        let scale = m_len as f64;
        let first = (start + lo as i64) as usize;
        for ((k, &(c1, s1)), o) in buf.kernel[lo..hi].iter().zip(&self.window_cos[lo..hi]).zip(&mut out[first..]) {
            let cos1 = c1 * cf + s1 * sf; // cos(2π(n − frac)/M)
            let cos2 = 2.0 * cos1 * cos1 - 1.0;
            let w = 0.42 - 0.5 * cos1 + 0.08 * cos2;
            *o += k / scale * w;
        }
    }
}

/// The per-kernel work buffers of one `render` call.
struct Buffers {
    spectrum: Vec<Complex64>,
    kernel: Vec<f64>,
    scratch: Vec<Complex64>,
}

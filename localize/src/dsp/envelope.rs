//! Envelope detection (paper Section III-C): square, low-pass, square root.
//!
//! The low-pass is a centred Hann-weighted moving average of about `length` samples (default
//! 50 at 16 kHz, the paper's filter length; 51 taps, see [`rms_envelope`]), so the envelope
//! is not delayed. A plain (box) average of that length is wider than an echo pulse of a
//! 400–1200 Hz band (about 20 samples) and turns each echo into a flat plateau with a ripple
//! on top, which peak detection would read as two echoes at its edges; the Hann weights make
//! one rounded peak at the echo. The square root returns the envelope to amplitude units, so
//! that the detection threshold is a share of the echo amplitude. A Hilbert envelope
//! |h + jℋ{h}| is offered as an option.

use crate::numeric::dot;

/// RMS envelope: √(Hann-weighted average of h² over about `length` samples, centred).
///
/// The window has the odd length 2⌊length/2⌋ + 1, symmetric about its middle tap, so that
/// the average at sample i is centred on i: an even-length window has no middle tap and
/// would delay every echo by half a sample (5.4 mm of range at 16 kHz, the same sign for
/// every echo, which the joint solve cannot average away).
pub fn rms_envelope(h: &[f64], length: usize) -> Vec<f64> {
    let half = length / 2;
    let len = 2 * half + 1;
    let w: Vec<f64> = (0..len).map(|k| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * (k as f64 + 1.0) / (len as f64 + 1.0)).cos()).collect();
    let norm: f64 = w.iter().sum();
    let sq: Vec<f64> = h.iter().map(|v| v * v).collect();
    let n = h.len();
    (0..n)
        .map(|i| {
            // Weights k with 0 ≤ i + k − half < n, summed in order of k.
            let k0 = half.saturating_sub(i);
            let k1 = len.min(n + half - i);
            let first = i + k0 - half;
            (dot(&w[k0..k1], &sq[first..first + k1 - k0]) / norm).sqrt()
        })
        .collect()
}

/// Hilbert envelope |h + jℋ{h}| via the analytic signal.
pub fn hilbert_envelope(h: &[f64]) -> Vec<f64> {
    let n = h.len();
    if n < 2 {
        return h.iter().map(|v| v.abs()).collect();
    }
    let mut planner = rustfft::FftPlanner::<f64>::new();
    let mut x: Vec<rustfft::num_complex::Complex64> = h.iter().map(|&v| v.into()).collect();
    planner.plan_fft_forward(n).process(&mut x);
    for (k, v) in x.iter_mut().enumerate() {
        let g = if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
            1.0
        } else if k < n.div_ceil(2) {
            2.0
        } else {
            0.0
        };
        *v *= g / n as f64;
    }
    planner.plan_fft_inverse(n).process(&mut x);
    x.iter().map(|c| c.norm()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelopes_of_a_tone_burst_are_its_amplitude() {
        let h: Vec<f64> = (0..4000).map(|i| 0.7 * (2.0 * std::f64::consts::PI * 800.0 * i as f64 / 16000.0).sin()).collect();
        let rms = rms_envelope(&h, 200);
        assert!((rms[2000] * 2f64.sqrt() - 0.7).abs() < 1e-3);
        let hil = hilbert_envelope(&h);
        assert!((hil[2000] - 0.7).abs() < 1e-3);
    }

    #[test]
    fn the_rms_envelope_of_an_impulse_peaks_on_it_for_even_and_odd_lengths() {
        for length in [1, 2, 49, 50] {
            let mut h = vec![0.0; 200];
            h[100] = 1.0;
            let env = rms_envelope(&h, length);
            let top = (0..200).max_by(|&a, &b| env[a].total_cmp(&env[b])).unwrap();
            assert_eq!(top, 100, "length {length}");
            for k in 1..40 {
                assert!((env[100 - k] - env[100 + k]).abs() < 1e-12, "length {length}, ±{k}: not symmetric");
            }
        }
    }
}

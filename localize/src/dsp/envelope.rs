//! Envelope detection (paper Section III-C): square, low-pass, square root.
//!
//! The low-pass is a centred Hann-weighted moving average of `length` samples (default 50 at
//! 16 kHz, the paper's filter length), so the envelope is not delayed. A plain (box) average
//! of that length is wider than an echo pulse of a 400–1200 Hz band (about 20 samples) and
//! turns each echo into a flat plateau with a ripple on top, which peak detection would read
//! as two echoes at its edges; the Hann weights make one rounded peak at the echo. The square
//! root returns the envelope to amplitude units, so that the detection threshold is a share
//! of the echo amplitude. A Hilbert envelope |h + jℋ{h}| is offered as an option.

/// RMS envelope: √(Hann-weighted average of h² over `length` samples, centred).
pub fn rms_envelope(h: &[f64], length: usize) -> Vec<f64> {
    let len = length.max(1);
    let w: Vec<f64> = (0..len).map(|k| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * (k as f64 + 0.5) / len as f64).cos()).collect();
    let norm: f64 = w.iter().sum();
    let half = len / 2;
    let sq: Vec<f64> = h.iter().map(|v| v * v).collect();
    (0..h.len())
        .map(|i| {
            let mut acc = 0.0;
            for (k, wk) in w.iter().enumerate() {
                if let Some(j) = (i + k).checked_sub(half)
                    && let Some(v) = sq.get(j)
                {
                    acc += wk * v;
                }
            }
            (acc / norm).sqrt()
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
}

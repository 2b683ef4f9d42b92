//! Zero-phase Butterworth band-pass, applied in the frequency domain.
//!
//! The analogue band-pass Butterworth of order n has |B(f)|² = 1/(1 + ((f² − f₀²)/(f·Δf))^{2n})
//! with f₀ = √(f_l·f_u) and Δf = f_u − f_l (−3 dB at f_l and f_u). Forward–backward filtering
//! with a Butterworth in second-order sections applies exactly |B|² with zero phase; applying
//! |B(f)|² to the spectrum does the same without the edge transients, and costs nothing extra
//! because the front-end is in the frequency domain already.

/// |B(f)|² of an order-`order` Butterworth band-pass between `low_hz` and `high_hz`.
pub fn butterworth_bandpass_power(f_hz: f64, low_hz: f64, high_hz: f64, order: u32) -> f64 {
    if f_hz <= 0.0 {
        return 0.0;
    }
    let f0_sq = low_hz * high_hz;
    let x = (f_hz * f_hz - f0_sq) / (f_hz * (high_hz - low_hz));
    1.0 / (1.0 + x.powi(2 * order as i32))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minus_three_db_at_the_edges_unity_at_centre() {
        let (l, u) = (400.0, 1200.0);
        assert!((butterworth_bandpass_power(l, l, u, 4) - 0.5).abs() < 1e-12);
        assert!((butterworth_bandpass_power(u, l, u, 4) - 0.5).abs() < 1e-12);
        assert!((butterworth_bandpass_power((l * u as f64).sqrt(), l, u, 4) - 1.0).abs() < 1e-12);
        // Order 4 falls by 24 dB per octave of the band-pass variable far outside the band.
        assert!(butterworth_bandpass_power(100.0, l, u, 4) < 1e-4);
        assert!(butterworth_bandpass_power(4000.0, l, u, 4) < 1e-4);
    }
}

//! The first higher-order mode (1,1) that an off-axis sensor excites and hears.
//!
//! In a rigid circular duct of radius a the pressure modes are J_m(j′_mn r/a)·cos(mφ); the
//! first, (1,1), has j′₁₁ = 1.8412 (the first zero of J₁′) and cuts on at
//! f₁₁ = j′₁₁·c/(2πa) = 1.8412·c/(π d) (docs/physics.md §1: 1340 Hz in a 150 mm pipe). Above
//! cut-on it travels with the axial wavenumber k_z = √(k² − k_c²), k_c = j′₁₁/a, so its phase
//! velocity is c·k/k_z and its group velocity c_g = c·√(1 − (f₁₁/f)²): dispersive, slow near
//! cut-on. Below cut-on it is evanescent.
//!
//! **Coupling.** The modal expansion of a point source's field in a duct (e.g. Rienstra &
//! Hirschberg, *An Introduction to Acoustics*, §7.3) weights each mode by
//! ψ(r_s)ψ(r_m)/(Λ·k_z), with ψ the mode shape and Λ = ⟨ψ²⟩ over the cross-section; the plane
//! wave has ψ = 1, Λ = 1 and 1/k. For a loudspeaker and microphone at the same radius r = ρa
//! the (1,1) pair (cos φ and sin φ, degenerate) therefore adds, relative to the plane wave,
//!
//! > C(ρ)·k/k_z,   C(ρ) = J₁(j′₁₁ρ)² / (½(1 − 1/j′₁₁²)·J₁(j′₁₁)²),
//!
//! independent of the azimuth: 0 on the axis, 1.40 at ρ = 0.5, 2.84 at the wall. The factor
//! k/k_z is the modal resonance at cut-on, which makes the clutter strongest just above f₁₁.
//!
//! **Approximations** (documented, not derived from a 3-D model):
//! * every scatterer reflects and transmits the (1,1) mode with its plane-wave coefficients,
//!   and converts no energy between modes;
//! * the modal gain k/k_z is capped at [`MAX_MODAL_GAIN`] (losses bound it in a real pipe);
//! * the wall loss of the mode is the plane-wave loss times k/k_z (a wave bouncing at the
//!   grazing angle travels k/k_z further per metre of pipe).

use rustfft::num_complex::Complex64;

/// j′₁₁, the first zero of the derivative of the Bessel function J₁.
pub const MODE_11_ROOT: f64 = 1.841_183_781_3;

/// Cap of the modal gain |k/k_z| near cut-on.
pub const MAX_MODAL_GAIN: f64 = 10.0;

/// The Bessel function J₁(x), by its power series (accurate to 1e-14 for |x| ≤ 4, the range
/// needed here: j′₁₁·ρ ≤ 1.85).
pub fn bessel_j1(x: f64) -> f64 {
    let q = -(x * x) / 4.0;
    let mut term = x / 2.0;
    let mut sum = term;
    for m in 1..40 {
        term *= q / (m as f64 * (m + 1) as f64);
        sum += term;
        if term.abs() < 1e-17 * sum.abs() {
            break;
        }
    }
    sum
}

/// C(ρ) of the module docs: the (1,1) mode's excitation × reception relative to the plane
/// wave, for a co-located source and receiver at r = ρ·a (ρ clamped to [0, 1]).
pub fn coupling(radius_ratio: f64) -> f64 {
    let rho = radius_ratio.clamp(0.0, 1.0);
    let j = MODE_11_ROOT;
    let norm = 0.5 * (1.0 - 1.0 / (j * j)) * bessel_j1(j).powi(2);
    bessel_j1(j * rho).powi(2) / norm
}

/// Cut-on frequency in Hz of the (1,1) mode in a pipe of internal `diameter_m`.
pub fn cut_on_hz(diameter_m: f64, speed_of_sound_mps: f64) -> f64 {
    MODE_11_ROOT * speed_of_sound_mps / (std::f64::consts::PI * diameter_m)
}

/// Group velocity c·√(1 − (f₁₁/f)²) of the (1,1) mode at `frequency_hz` (0 below cut-on).
pub fn group_velocity_mps(frequency_hz: f64, cut_on_hz: f64, speed_of_sound_mps: f64) -> f64 {
    speed_of_sound_mps * (1.0 - (cut_on_hz / frequency_hz).powi(2)).max(0.0).sqrt()
}

/// k_z = √(k² − k_c²) for a complex wavenumber k = (ω − jσ)/c: the principal root, whose
/// non-positive imaginary part makes e^{−jk_z L} decay (propagating with loss above cut-on,
/// evanescent below).
pub fn axial_wavenumber(k: Complex64, k_c: f64) -> Complex64 {
    let kz = (k * k - k_c * k_c).sqrt();
    if kz.im > 0.0 { -kz } else { kz }
}

/// The modal gain k/k_z, its magnitude capped at [`MAX_MODAL_GAIN`].
pub fn modal_gain(k: Complex64, kz: Complex64) -> Complex64 {
    let g = k / kz;
    let m = g.norm();
    if !m.is_finite() {
        Complex64::new(MAX_MODAL_GAIN, 0.0)
    } else if m > MAX_MODAL_GAIN {
        g * (MAX_MODAL_GAIN / m)
    } else {
        g
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bessel_j1_matches_tabulated_values_and_peaks_at_the_mode_root() {
        // Abramowitz & Stegun table 9.1.
        for (x, j1) in [(0.5, 0.242_268_457_7), (1.0, 0.440_050_585_7), (2.0, 0.576_724_807_8), (3.0, 0.339_058_958_5)] {
            assert!((bessel_j1(x) - j1).abs() < 1e-9, "J1({x})");
        }
        let h = 1e-5;
        let slope = (bessel_j1(MODE_11_ROOT + h) - bessel_j1(MODE_11_ROOT - h)) / (2.0 * h);
        assert!(slope.abs() < 1e-9, "J1' at j'11 = {slope}");
    }

    #[test]
    fn coupling_is_zero_on_axis_and_grows_to_the_wall() {
        assert_eq!(coupling(0.0), 0.0);
        let mut prev = 0.0;
        for i in 1..=10 {
            let c = coupling(i as f64 / 10.0);
            assert!(c > prev);
            prev = c;
        }
        // At the wall: 1/(½(1 − 1/j²)).
        let j = MODE_11_ROOT;
        assert!((coupling(1.0) - 2.0 / (1.0 - 1.0 / (j * j))).abs() < 1e-12);
    }

    /// f_c = j′₁₁·c/(π·D), j′₁₁ = 1.8412 (the first zero of J₁′): 1340 Hz in a 150 mm pipe,
    /// half that in a pipe twice as wide (Kinsler, Frey, Coppens and Sanders, *Fundamentals of
    /// Acoustics*, 4th ed., §9; docs/physics.md §1).
    #[test]
    fn the_cut_on_of_a_150_mm_pipe_is_1340_hz_and_halves_with_twice_the_bore() {
        assert!((cut_on_hz(0.15, 343.0) - 1340.0).abs() < 1.0);
        assert!((cut_on_hz(0.3, 343.0) - 670.0).abs() < 1.0);
    }

    /// The group velocity dω/dk_z of the dispersion relation equals c√(1 − (f_c/f)²).
    #[test]
    fn group_velocity_is_the_slope_of_the_dispersion_relation() {
        let (c, a) = (343.0, 0.075);
        let kc = MODE_11_ROOT / a;
        let fc = kc * c / (2.0 * std::f64::consts::PI);
        for f in [1.1 * fc, 1.5 * fc, 3.0 * fc] {
            let w = 2.0 * std::f64::consts::PI * f;
            let dw = 1e-3;
            let kz = |w: f64| axial_wavenumber(Complex64::new(w / c, 0.0), kc).re;
            let numeric = 2.0 * dw / (kz(w + dw) - kz(w - dw));
            assert!((numeric - group_velocity_mps(f, fc, c)).abs() < 1e-6 * c, "f = {f}");
        }
        // Below cut-on the mode decays.
        let kz = axial_wavenumber(Complex64::new(0.5 * kc, -1e-3), kc);
        assert!(kz.im < 0.0 && kz.re.abs() < 1e-2);
    }
}

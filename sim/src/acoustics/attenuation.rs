//! Viscothermal (Kirchhoff wide-tube) attenuation along a pipe.
//!
//! α(f) = (1/(a·c))·√(ω·ν/2)·(1 + (γ−1)/√Pr) Np/m for a pipe of radius a (Kirchhoff; Weston
//! 1953 gives the same to 0.3 %). The full propagation constant is Γ = α + j(ω/c + α): the
//! wave is delayed by L/c, attenuated by e^{−αL} and given a small extra phase lag αL
//! (dispersion). As a function of s = jω, αL(1+j) = β·L·√s with β = √ν(1+(γ−1)/√Pr)/(a·c),
//! which is analytic in the right half-plane, so the loss filter is causal.
//!
//! Because α ∝ 1/a, a path through several pipes is summarised by one *loss length*
//! Λ = Σ mᵢ·Lᵢ/aᵢ (mᵢ the pipe's loss multiplier); its loss is then e^{−Λ·K(f)(1+j)} with
//! K(f) = √(π f ν)(1 + (γ−1)/√Pr)/c.

use super::medium::{HEAT_CAPACITY_RATIO, KINEMATIC_VISCOSITY_M2PS, PRANDTL};
use rustfft::num_complex::Complex64;

/// K(f) in the module docs: the attenuation in Np for a loss length Λ = 1 (L = a).
pub fn loss_per_unit_length(frequency_hz: f64, speed_of_sound_mps: f64) -> f64 {
    let boundary = 1.0 + (HEAT_CAPACITY_RATIO - 1.0) / PRANDTL.sqrt();
    (std::f64::consts::PI * frequency_hz.abs() * KINEMATIC_VISCOSITY_M2PS).sqrt() * boundary / speed_of_sound_mps
}

/// The loss exponent β·Λ·√s of a loss length Λ at the complex frequency s = σ + jω, given
/// `root_s` = √s (principal root), for speed of sound `c`: the analytic continuation of
/// Λ·K(f)(1 + j), which it equals at s = jω. The exact solver evaluates losses here so that
/// their long √s tail is damped like every delay.
pub fn loss_exponent(loss_length: f64, root_s: Complex64, speed_of_sound_mps: f64) -> Complex64 {
    let boundary = 1.0 + (HEAT_CAPACITY_RATIO - 1.0) / PRANDTL.sqrt();
    root_s * (loss_length * KINEMATIC_VISCOSITY_M2PS.sqrt() * boundary / speed_of_sound_mps)
}

/// Attenuation α in Np/m of a pipe of internal `diameter_m` at `frequency_hz`.
pub fn attenuation_np_per_m(frequency_hz: f64, diameter_m: f64, speed_of_sound_mps: f64) -> f64 {
    loss_per_unit_length(frequency_hz, speed_of_sound_mps) / (diameter_m / 2.0)
}

/// The loss filter e^{−Λ·K(f)(1+j)} of a path with loss length Λ (excluding the L/c delay).
pub fn loss_factor(loss_length: f64, frequency_hz: f64, speed_of_sound_mps: f64) -> Complex64 {
    let a = loss_length * loss_per_unit_length(frequency_hz, speed_of_sound_mps);
    Complex64::from_polar((-a).exp(), -a)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values computed by hand from the formula (docs/physics.md §3).
    #[test]
    fn kirchhoff_attenuation_matches_reference_values() {
        let c = 343.0;
        let cases =
            [(500.0, 0.150, 8.8e-3), (1000.0, 0.150, 12.5e-3), (1000.0, 0.100, 18.7e-3), (1000.0, 0.225, 8.3e-3), (1000.0, 0.300, 6.2e-3)];
        for (f, d, expected) in cases {
            let alpha = attenuation_np_per_m(f, d, c);
            assert!((alpha - expected).abs() / expected < 0.01, "f={f} d={d}: {alpha} vs {expected}");
        }
    }

    #[test]
    fn loss_exponent_continues_the_real_frequency_loss() {
        for f in [100.0, 800.0, 3000.0] {
            let s = Complex64::new(0.0, 2.0 * std::f64::consts::PI * f);
            let a = 7.0 * loss_per_unit_length(f, 343.0);
            let e = loss_exponent(7.0, s.sqrt(), 343.0);
            assert!((e - Complex64::new(a, a)).norm() < 1e-12 * a, "{f} Hz");
        }
    }

    #[test]
    fn loss_grows_as_square_root_of_frequency() {
        let a1 = attenuation_np_per_m(250.0, 0.15, 343.0);
        let a4 = attenuation_np_per_m(1000.0, 0.15, 343.0);
        assert!((a4 / a1 - 2.0).abs() < 1e-12);
    }
}

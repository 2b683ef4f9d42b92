//! Visco-thermal wall loss along a pipe, to second order in the boundary-layer thickness
//! (docs/physics.md §3).
//!
//! The Zwikker–Kosten (Bessel) model gives the propagation constant of a pipe of radius a as
//! Γ = (s/c)·√((1 + (γ−1)F(z_t)) / (1 − F(z_v))), F(z) = 2I₁(z)/(z·I₀(z)), with the Stokes
//! numbers z_v = a√(s/ν) and z_t = z_v√Pr (s = jω). For the wide pipes of a network
//! (|z_v| > 300 in a 150 mm pipe at 100 Hz) the large-|z| expansion
//! I₁/I₀ = 1 − 1/(2z) − 1/(8z²) − … gives F = 2/z − 1/z² + O(z⁻³), and
//!
//!   Γ = s/c + C₁·√ν·√s/(a·c) + C₂·ν/(a²·c) + O(a⁻³),
//!   C₁ = 1 + (γ−1)/√Pr,  C₂ = 1 + (γ−1)/√Pr − γ(γ−1)/(2·Pr).
//!
//! The first term is the delay, the second Kirchhoff's wide-tube loss (∝ √f, with an equal
//! phase lag), the third a frequency-independent attenuation (C₂ = 1.08 for air: 0.2 % of the
//! loss at 100 Hz in a 150 mm pipe, 0.06 % at 1.3 kHz). Both loss terms are analytic in s in
//! the right half plane, so the loss filter is causal. The neglected O(a⁻³) term is below
//! 10⁻⁵ of Γ − s/c for |z_v| > 100 (tested against the Bessel form).
//!
//! Because the two terms scale as 1/a and 1/a², a path through several pipes is summarised by
//! its [`LossLength`] Λ = (Σ mᵢLᵢ/aᵢ, Σ mᵢLᵢ/aᵢ²), mᵢ the pipe's loss multiplier.

use crate::network::medium::Medium;
use rustfft::num_complex::Complex64;
use std::f64::consts::PI;

/// A path's loss lengths: Σ m·L/a (first order, dimensionless) and Σ m·L/a² (second order, 1/m).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LossLength {
    /// Σ m·L/a.
    pub per_radius: f64,
    /// Σ m·L/a², in 1/m.
    pub per_radius_sq: f64,
}

impl LossLength {
    /// The loss length per metre of a pipe of radius `radius_m` with loss multiplier `multiplier`.
    pub fn per_metre(radius_m: f64, multiplier: f64) -> Self {
        Self { per_radius: multiplier / radius_m, per_radius_sq: multiplier / (radius_m * radius_m) }
    }

    /// This loss length per metre over `length_m` metres (or scaled by any factor).
    pub fn times(self, length_m: f64) -> Self {
        Self { per_radius: self.per_radius * length_m, per_radius_sq: self.per_radius_sq * length_m }
    }
}

impl std::ops::Add for LossLength {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self { per_radius: self.per_radius + o.per_radius, per_radius_sq: self.per_radius_sq + o.per_radius_sq }
    }
}

/// Attenuation in Np per unit of each loss length, at one frequency ([`WallLoss::at`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attenuation {
    per_radius: f64,
    per_radius_sq: f64,
}

impl Attenuation {
    /// The attenuation in Np of `loss`.
    pub fn np(&self, loss: LossLength) -> f64 {
        self.per_radius * loss.per_radius + self.per_radius_sq * loss.per_radius_sq
    }
}

/// The wall-loss model of one medium: Γ − s/c = β₁·√s/a + β₂/a² (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallLoss {
    /// β₁ = C₁·√ν/c, in √s·… such that β₁·Λ₁·√s is the first-order exponent.
    first: f64,
    /// β₂ = C₂·ν/c, in m: β₂·Λ₂ is the second-order exponent in Np.
    second: f64,
}

impl WallLoss {
    /// The model for `medium`.
    pub fn new(medium: &Medium) -> Self {
        let (g, pr, nu, c) = (medium.heat_capacity_ratio, medium.prandtl, medium.kinematic_viscosity_m2ps, medium.speed_of_sound_mps);
        let c1 = 1.0 + (g - 1.0) / pr.sqrt();
        let c2 = c1 - g * (g - 1.0) / (2.0 * pr);
        Self { first: c1 * nu.sqrt() / c, second: c2 * nu / c }
    }

    /// The loss exponent at the complex frequency s (given `root_s` = √s, principal root):
    /// the path is multiplied by e^{−exponent}. At s = jω its real part is the attenuation in
    /// Np and its imaginary part the extra phase lag.
    pub fn exponent(&self, loss: LossLength, root_s: Complex64) -> Complex64 {
        root_s * (self.first * loss.per_radius) + self.second * loss.per_radius_sq
    }

    /// The exponent at the real frequency `frequency_hz` ([`WallLoss::exponent`] at s = jω).
    pub fn exponent_at(&self, loss: LossLength, frequency_hz: f64) -> Complex64 {
        // √(jω) = √(ω/2)·(1 + j).
        let r = (PI * frequency_hz.abs()).sqrt();
        self.exponent(loss, Complex64::new(r, r))
    }

    /// The attenuation in Np of `loss` at `frequency_hz`.
    pub fn attenuation_np(&self, loss: LossLength, frequency_hz: f64) -> f64 {
        self.at(frequency_hz).np(loss)
    }

    /// The attenuation rates at `frequency_hz`, for loops that weigh many paths at one
    /// frequency (the path search's pruning) without a square root each.
    pub fn at(&self, frequency_hz: f64) -> Attenuation {
        Attenuation { per_radius: self.first * (PI * frequency_hz.abs()).sqrt(), per_radius_sq: self.second }
    }

    /// Attenuation α in Np/m of a pipe of internal `diameter_m` at `frequency_hz`.
    pub fn np_per_m(&self, frequency_hz: f64, diameter_m: f64) -> f64 {
        self.attenuation_np(LossLength::per_metre(diameter_m / 2.0, 1.0), frequency_hz)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kirchhoff_air() -> Medium {
        Medium { speed_of_sound_mps: 343.0, density_kg_m3: 1.2, kinematic_viscosity_m2ps: 1.5e-5, heat_capacity_ratio: 1.4, prandtl: 0.71 }
    }

    /// α(f) = √(ων/2)(1 + (γ−1)/√Pr)/(a c) + C₂ν/(a²c), computed by hand for ν = 1.5·10⁻⁵,
    /// γ = 1.4, Pr = 0.71, c = 343 (docs/physics.md §3).
    #[test]
    fn attenuation_matches_reference_values() {
        let w = WallLoss::new(&kirchhoff_air());
        let cases =
            [(500.0, 0.150, 8.8e-3), (1000.0, 0.150, 12.5e-3), (1000.0, 0.100, 18.7e-3), (1000.0, 0.225, 8.3e-3), (1000.0, 0.300, 6.2e-3)];
        for (f, d, expected) in cases {
            let alpha = w.np_per_m(f, d);
            assert!((alpha - expected).abs() / expected < 0.01, "f={f} d={d}: {alpha} vs {expected}");
        }
    }

    /// I₁(z)/I₀(z) by its continued fraction 1/(2/z + 1/(4/z + 1/(6/z + …))), evaluated from
    /// the tail: exact to rounding once the depth exceeds |z| by a margin.
    fn bessel_ratio(z: Complex64) -> Complex64 {
        let depth = (4.0 * z.norm()) as usize + 200;
        let mut tail = Complex64::new(0.0, 0.0);
        for n in (1..=depth).rev() {
            tail = 1.0 / (2.0 * n as f64 / z + tail);
        }
        tail
    }

    /// Γ − s/c of the full Zwikker–Kosten model (module docs) for a pipe of radius `a`.
    fn bessel_loss(m: &Medium, a: f64, f: f64) -> Complex64 {
        let s = Complex64::new(0.0, 2.0 * PI * f);
        let zv = a * (s / m.kinematic_viscosity_m2ps).sqrt();
        let zt = zv * m.prandtl.sqrt();
        let big_f = |z: Complex64| 2.0 * bessel_ratio(z) / z;
        let g = m.heat_capacity_ratio;
        s / m.speed_of_sound_mps * (((1.0 + (g - 1.0) * big_f(zt)) / (1.0 - big_f(zv))).sqrt() - 1.0)
    }

    /// The second-order model against the Bessel form: its error falls as |z_v|⁻³ (the next
    /// term), and it is far below the first-order (Kirchhoff) model's.
    #[test]
    fn second_order_loss_matches_the_bessel_model() {
        let m = Medium::from_temperature(20.0, 0.5);
        let w = WallLoss::new(&m);
        for (a, f) in [(0.075, 100.0), (0.075, 1300.0), (0.01, 200.0), (0.25, 50.0), (0.003, 100.0)] {
            let exact = bessel_loss(&m, a, f);
            let loss = LossLength::per_metre(a, 1.0);
            let second = w.exponent_at(loss, f);
            let first = w.exponent_at(LossLength { per_radius_sq: 0.0, ..loss }, f);
            let zv = a * (2.0 * PI * f / m.kinematic_viscosity_m2ps).sqrt();
            let err2 = (second - exact).norm() / exact.norm();
            let err1 = (first - exact).norm() / exact.norm();
            assert!(err2 < 1.5 / (zv * zv), "a={a} f={f}: second-order error {err2:.2e}, |z_v| = {zv:.0}");
            assert!(err2 < 0.05 * err1, "a={a} f={f}: {err2:.2e} vs first order {err1:.2e}");
        }
    }

    #[test]
    fn exponent_at_continues_the_complex_frequency_form() {
        let w = WallLoss::new(&kirchhoff_air());
        let loss = LossLength { per_radius: 7.0, per_radius_sq: 90.0 };
        for f in [100.0, 800.0, 3000.0] {
            let s = Complex64::new(0.0, 2.0 * PI * f);
            assert!((w.exponent(loss, s.sqrt()) - w.exponent_at(loss, f)).norm() < 1e-12);
        }
    }

    #[test]
    fn first_order_loss_grows_as_square_root_of_frequency() {
        let w = WallLoss::new(&kirchhoff_air());
        let loss = LossLength { per_radius: 10.0, per_radius_sq: 0.0 };
        assert!((w.attenuation_np(loss, 1000.0) / w.attenuation_np(loss, 250.0) - 2.0).abs() < 1e-12);
    }
}

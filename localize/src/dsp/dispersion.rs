//! The pipe's viscothermal dispersion, removed from echo distances.
//!
//! In a pipe of radius a the wall's boundary layers slow the plane wave as they attenuate it:
//! Kirchhoff's wide-tube propagation constant is k = ω/c + (1 − j)·α(ω) with
//! α = C₁·√(ν·ω/2)/(a·c) and C₁ = 1 + (γ − 1)/√Pr (Kirchhoff 1868; Zwikker and Kosten,
//! *Sound Absorbing Materials*, 1949, ch. 2). An echo's envelope arrives at the group delay,
//! whose slowness dk/dω = 1/c + α/(2ω) exceeds 1/c by the fraction
//! ε(ω) = C₁·√ν/(2a·√(2ω)): 3.9·10⁻⁴ at 750 Hz in a 150 mm pipe, 5.9·10⁻⁴ in a 100 mm one.
//! Ranged at c, every echo reads long by ε·ξ — 3 cm at 75 m — and with only the start known
//! the whole trajectory stretches by as much, far outside the joint solve's σ.
//!
//! The front end weighs the band it keeps; the echo's energy within it is tilted toward the
//! low frequencies by the round trip's loss e^{−4α(ω)ξ}, so the delay's excess is taken as
//! the energy-weighted mean ε̄(ξ) = ∫ε·e^{−4αξ} dω / ∫e^{−4αξ} dω over the band, and the range
//! is ξ/(1 + ε̄(ξ)). Approximations, each said where it enters: air at 20 °C (ν, γ, Pr: ν
//! changes by 6 % over ±10 °C and ε as its square root), a smooth pipe (a rough or wet
//! wall's extra loss, unknown to the robot, is not modelled), the band flat between its
//! edges, and one bore for every path (a lateral's narrower pipe slows the echoes that
//! detour through it more).

/// Kinematic viscosity of air at 20 °C, m²/s.
const KINEMATIC_VISCOSITY_M2PS: f64 = 1.516e-5;
/// Ratio of specific heats of air.
const HEAT_CAPACITY_RATIO: f64 = 1.4;
/// Prandtl number of air.
const PRANDTL: f64 = 0.71;
/// Frequencies at which the band's mean is taken.
const BAND_POINTS: usize = 64;

/// The dispersion of a pipe's wall for echoes in a band.
#[derive(Debug, Clone, PartialEq)]
pub struct Dispersion {
    /// Per band frequency: ε(ω) and the attenuation α(ω), Np/m.
    terms: Vec<(f64, f64)>,
}

impl Dispersion {
    /// For a pipe of internal diameter `diameter_m`, the band `band_hz` and speed `c` m/s.
    pub fn new(diameter_m: f64, band_hz: (f64, f64), c: f64) -> Self {
        let a = diameter_m / 2.0;
        let c1 = 1.0 + (HEAT_CAPACITY_RATIO - 1.0) / PRANDTL.sqrt();
        let root_nu = KINEMATIC_VISCOSITY_M2PS.sqrt();
        let terms = (0..BAND_POINTS)
            .map(|k| {
                let f = band_hz.0 + (band_hz.1 - band_hz.0) * (k as f64 + 0.5) / BAND_POINTS as f64;
                let w = 2.0 * std::f64::consts::PI * f;
                (c1 * root_nu / (2.0 * a * (2.0 * w).sqrt()), c1 * root_nu * (w / 2.0).sqrt() / (a * c))
            })
            .collect();
        Self { terms }
    }

    /// ε̄(ξ): the fraction by which an echo from range `xi_m` arrives late, against c.
    pub fn excess(&self, xi_m: f64) -> f64 {
        let (num, den) = self.terms.iter().fold((0.0, 0.0), |(n, d), &(eps, alpha)| {
            let w = (-4.0 * alpha * xi_m).exp();
            (n + eps * w, d + w)
        });
        num / den
    }

    /// The range of an echo that ranged `xi_m` at c.
    pub fn range(&self, xi_m: f64) -> f64 {
        xi_m / (1.0 + self.excess(xi_m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At a single frequency the excess is Kirchhoff's α/(2ω)·c, computed here from the
    /// textbook's attenuation: α = C₁·√(ω·ν/2)/(a·c).
    #[test]
    fn a_narrow_band_gives_kirchhoffs_group_slowness() {
        let (d, f, c) = (0.15, 750.0, 343.0);
        let w = 2.0 * std::f64::consts::PI * f;
        let alpha = (1.0 + 0.4 / 0.71_f64.sqrt()) * (w * 1.516e-5 / 2.0).sqrt() / (d / 2.0 * c);
        let want = alpha * c / (2.0 * w);
        let got = Dispersion::new(d, (f - 0.01, f + 0.01), c).excess(1.0);
        assert!((got - want).abs() < 1e-3 * want, "{got:e} vs {want:e}");
        assert!((3.8e-4..4.0e-4).contains(&got), "{got:e}");
    }

    /// The excess scales as 1/a, and grows with range as the loss tilts the band's energy
    /// toward the slower low frequencies; the range is the reading divided by 1 + ε̄.
    #[test]
    fn narrower_pipes_and_longer_paths_delay_more() {
        let wide = Dispersion::new(0.15, (400.0, 1200.0), 343.0);
        let narrow = Dispersion::new(0.10, (400.0, 1200.0), 343.0);
        assert!((narrow.excess(0.0) / wide.excess(0.0) - 1.5).abs() < 1e-9);
        assert!(wide.excess(75.0) > wide.excess(10.0) && wide.excess(10.0) > wide.excess(0.0));
        let xi = 50.0;
        assert!((wide.range(xi) * (1.0 + wide.excess(xi)) - xi).abs() < 1e-12);
    }
}

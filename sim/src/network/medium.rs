//! The air in the pipes: one [`Medium`] value, built once from a layout's `[medium]` table and
//! passed by reference to every model that needs a property of the air (docs/physics.md §1).
//!
//! The properties follow the temperature and the humidity through the fits of A. Ernoult,
//! "Effect of air humidity and carbon dioxide in the sound propagation for the modeling of wind
//! musical instruments", Inria research report RR-9500 (2023), for air with 420 ppm of CO₂: the
//! heat capacity C_p, the ratio of specific heats γ, the density ρ and the speed of sound c of
//! humid air, and the viscosity μ and thermal conductivity κ of dry air. From them the
//! kinematic viscosity ν = μ/ρ, the Prandtl number Pr = μC_p/κ and the thermal diffusivity
//! κ/(ρC_p) = ν/Pr. The same fits are openwind's default air, so the two codes agree on the air
//! when they are compared (`python/tests/test_openwind.py`).

/// Default speed of sound in m/s, the paper's value, used when `[medium]` gives neither a speed
/// nor a temperature.
pub const DEFAULT_SPEED_OF_SOUND_MPS: f64 = 343.0;
/// Temperature in °C of the air when the layout gives none.
pub const DEFAULT_TEMPERATURE_C: f64 = 20.0;
/// Relative humidity (0–1) of the air when the layout gives none: openwind's default, and the
/// middle of the range; sewer air is often near saturation (set `relative_humidity = 1`).
pub const DEFAULT_RELATIVE_HUMIDITY: f64 = 0.5;

const ZERO_CELSIUS_K: f64 = 273.15;
const T20_K: f64 = ZERO_CELSIUS_K + 20.0;
/// Molar fraction of water vapour at 20 °C and 50 % relative humidity, the fits' reference.
const H_REF: f64 = 1.1571e-2;

/// The properties of the air that the acoustic models use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Medium {
    /// Speed of sound c in m/s.
    pub speed_of_sound_mps: f64,
    /// Density ρ in kg/m³.
    pub density_kg_m3: f64,
    /// Kinematic viscosity ν = μ/ρ in m²/s.
    pub kinematic_viscosity_m2ps: f64,
    /// Ratio of specific heats γ.
    pub heat_capacity_ratio: f64,
    /// Prandtl number Pr = μC_p/κ.
    pub prandtl: f64,
}

impl Default for Medium {
    /// The paper's c = 343 m/s, every other property at 20 °C and 50 % relative humidity.
    fn default() -> Self {
        Self::with_speed_of_sound(DEFAULT_SPEED_OF_SOUND_MPS, DEFAULT_TEMPERATURE_C, DEFAULT_RELATIVE_HUMIDITY)
    }
}

impl Medium {
    /// Air at `temperature_c` °C and `relative_humidity` (0–1), every property from the fits of
    /// the module docs. The caller checks the ranges (`Network::from_layout`).
    pub fn from_temperature(temperature_c: f64, relative_humidity: f64) -> Self {
        let t = temperature_c + ZERO_CELSIUS_K;
        // Molar fraction of water vapour: the saturation pressure's fit (Zuckerwar, Handbook of
        // the speed of sound in real gases, §16.3.3) times the relative humidity.
        let h = relative_humidity * 10f64.powf(5.21899 - 5.8294 * T20_K / t - 1.0252 * (T20_K / t).powi(2));
        let dh = h - H_REF;
        let dt = t / T20_K - 1.0;
        let cp = 1012.25 * (1.0 + 0.5438 * dh + 0.638 * dh * dh + 9.52e-3 * dt + 4.06e-2 * dt * dt);
        let gamma = 1.40108 * (1.0 - 0.060 * dh - 0.0087 * dt);
        let rho = 1.19930 * T20_K / t * (1.0 - 0.3767 * dh - 0.00291 * dt);
        let c = 343.986 * (t / T20_K * (1.0 + 0.314 * dh)).sqrt();
        let mu = 1.8206e-5 * (1.0 + 0.77013 * dt);
        let kappa = 2.5562e-2 * (1.0 + 0.8490 * dt);
        Self {
            speed_of_sound_mps: c,
            density_kg_m3: rho,
            kinematic_viscosity_m2ps: mu / rho,
            heat_capacity_ratio: gamma,
            prandtl: mu * cp / kappa,
        }
    }

    /// Air whose speed of sound is given explicitly (a measured value, or the paper's 343 m/s):
    /// c as given, the other properties at `temperature_c` and `relative_humidity`.
    pub fn with_speed_of_sound(speed_of_sound_mps: f64, temperature_c: f64, relative_humidity: f64) -> Self {
        Self { speed_of_sound_mps, ..Self::from_temperature(temperature_c, relative_humidity) }
    }

    /// Thermal diffusivity κ/(ρC_p) = ν/Pr in m²/s.
    pub fn thermal_diffusivity_m2ps(&self) -> f64 {
        self.kinematic_viscosity_m2ps / self.prandtl
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference values of the report's fits at its reference point (20 °C, 50 %), and of dry
    /// air from tables (Kaye & Laby: c = 343.2 m/s at 20 °C, 331.3 m/s at 0 °C; ν = 1.51·10⁻⁵
    /// m²/s and Pr = 0.71 at 20 °C).
    #[test]
    fn air_matches_tabulated_values() {
        let a = Medium::from_temperature(20.0, 0.5);
        assert!((a.speed_of_sound_mps - 343.986).abs() < 1e-3);
        assert!((a.density_kg_m3 - 1.1993).abs() < 1e-4);
        let dry20 = Medium::from_temperature(20.0, 0.0);
        assert!((dry20.speed_of_sound_mps - 343.2).abs() < 0.3, "{}", dry20.speed_of_sound_mps);
        assert!((dry20.kinematic_viscosity_m2ps - 1.51e-5).abs() < 0.02e-5);
        assert!((dry20.prandtl - 0.71).abs() < 0.015);
        assert!((dry20.heat_capacity_ratio - 1.4).abs() < 0.003);
        let dry0 = Medium::from_temperature(0.0, 0.0);
        assert!((dry0.speed_of_sound_mps - 331.3).abs() < 0.4, "{}", dry0.speed_of_sound_mps);
    }

    #[test]
    fn warmer_and_wetter_air_is_faster_and_more_viscous() {
        let cold = Medium::from_temperature(5.0, 0.5);
        let warm = Medium::from_temperature(30.0, 0.5);
        assert!(warm.speed_of_sound_mps > cold.speed_of_sound_mps);
        assert!(warm.kinematic_viscosity_m2ps > cold.kinematic_viscosity_m2ps);
        assert!(Medium::from_temperature(20.0, 1.0).speed_of_sound_mps > Medium::from_temperature(20.0, 0.0).speed_of_sound_mps);
    }

    #[test]
    fn an_explicit_speed_overrides_only_c() {
        let m = Medium::with_speed_of_sound(340.0, 10.0, 0.8);
        let t = Medium::from_temperature(10.0, 0.8);
        assert_eq!(m.speed_of_sound_mps, 340.0);
        assert_eq!(
            (m.kinematic_viscosity_m2ps, m.prandtl, m.heat_capacity_ratio),
            (t.kinematic_viscosity_m2ps, t.prandtl, t.heat_capacity_ratio)
        );
        assert!((m.thermal_diffusivity_m2ps() - m.kinematic_viscosity_m2ps / m.prandtl).abs() < 1e-20);
    }
}

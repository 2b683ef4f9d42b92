//! The air in the pipes.

/// Ideal-gas speed of sound in dry air, c = 331.3·√(1 + T/273.15) m/s
/// (J. O. Smith, *Physical Audio Signal Processing*, "Speed of sound in air").
/// 337.3 m/s at 10 °C, 343.2 m/s at 20 °C.
pub fn speed_of_sound_from_temperature(temperature_c: f64) -> f64 {
    331.3 * (1.0 + temperature_c / 273.15).sqrt()
}

/// Default speed of sound in m/s, the paper's value.
pub const DEFAULT_SPEED_OF_SOUND_MPS: f64 = 343.0;

/// Kinematic viscosity of air in m²/s, used by the wall-loss model.
pub const KINEMATIC_VISCOSITY_M2PS: f64 = 1.50e-5;
/// Ratio of specific heats of air.
pub const HEAT_CAPACITY_RATIO: f64 = 1.4;
/// Prandtl number of air.
pub const PRANDTL: f64 = 0.71;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_of_sound_matches_tabulated_values() {
        assert!((speed_of_sound_from_temperature(10.0) - 337.3).abs() < 0.05);
        assert!((speed_of_sound_from_temperature(20.0) - 343.2).abs() < 0.05);
        assert!((speed_of_sound_from_temperature(0.0) - 331.3).abs() < 1e-12);
    }
}

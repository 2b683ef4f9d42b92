//! The virtual robot's drive: true positions and noisy odometry.

use super::settings::SurveySettings;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// True positions x_0..x_T and odometry u_1..u_T.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// True positions along the route in m.
    pub positions_m: Vec<f64>,
    /// Odometry: u_t = (x_t − x_{t−1}) + N(0, σu²).
    pub odometry_m: Vec<f64>,
}

/// Random stream of the trajectory (noise of recording i uses stream `RECORDING_STREAM + i`).
pub const TRAJECTORY_STREAM: u64 = 0;
/// First random stream of recordings.
pub const RECORDING_STREAM: u64 = 1 << 32;

/// Drives from `start_offset_m` to `route_length_m − end_offset_m` with steps
/// N(step_m, step_jitter_m²) (clamped to at least 10 % of step_m). The last recording is made
/// at the end point itself (the robot stops at the far manhole, whose position is known): it
/// is added as an extra pose when more than a quarter step remains, else it replaces the last
/// pose. Then odometry is drawn.
pub fn drive(s: &SurveySettings, route_length_m: f64) -> Trajectory {
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    rng.set_stream(TRAJECTORY_STREAM);
    let end = route_length_m - s.end_offset_m;
    let step = Normal::new(s.step_m, s.step_jitter_m).unwrap_or_else(|_| Normal::new(s.step_m, 0.0).expect("zero σ is valid"));
    let odo = Normal::new(0.0, s.sigma_u_m).unwrap_or_else(|_| Normal::new(0.0, 0.0).expect("zero σ is valid"));
    let mut positions = vec![s.start_offset_m];
    loop {
        let d = step.sample(&mut rng).max(0.1 * s.step_m);
        let next = positions[positions.len() - 1] + d;
        if next > end {
            break;
        }
        positions.push(next);
    }
    let last = positions.len() - 1;
    if end - positions[last] > 0.25 * s.step_m || last == 0 {
        positions.push(end);
    } else {
        positions[last] = end;
    }
    let odometry = positions.windows(2).map(|w| w[1] - w[0] + odo.sample(&mut rng)).collect();
    Trajectory { positions_m: positions, odometry_m: odometry }
}

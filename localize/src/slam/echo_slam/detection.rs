//! How likely an echo path's echo is to be detected, as a function of its strength.
//!
//! The front end keeps a peak when it stands out from its neighbours (`sensing`): an echo
//! within a resolution cell of a stronger arrival merges with it, one of opposite sign cancels,
//! and one near the threshold falls below it now and then. A strong echo is therefore heard at
//! nearly every pose, a weak one at about half (on the route family's recordings, with the
//! truth's labels: 0.96–1.0 of the arrivals within a factor two of the strongest, 0.57 at a
//! tenth of it, 0.38 at a thirtieth). A fixed detection probability undercharges the miss of a
//! strong track — the cheapest way for a shifted trajectory to drop the reflector that
//! contradicts it — and overcharges a weak one's. The curve is a logistic in the log-amplitude,
//!
//! P_d(ℓ) = 1 / (1 + exp(−(α + β·ℓ))), β ≥ 0,
//!
//! fitted by maximum likelihood to the hits and misses of the tracks of a solution (see
//! `echo_slam::detection_trials`), bounded to [`BOUNDS`].

/// The smallest and largest detection probability the curve gives.
pub const BOUNDS: (f64, f64) = (0.2, 0.99);

/// Fewer trials than this fit no curve (the prior's constant stays).
const MIN_TRIALS: u32 = 30;

/// The ridge on (α, β) that keeps the fit finite when every trial is a hit (a Gaussian prior
/// of σ 10 on each: far wider than any curve the data can show).
const RIDGE: f64 = 0.01;

/// One track's record: its mean log-amplitude ℓ and how often it was heard of how often it
/// could have been.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trials {
    /// Mean log-amplitude of its echoes (amplitudes relative to each recording's strongest).
    pub log_amplitude: f64,
    /// Poses at which it was heard.
    pub hits: u32,
    /// Poses at which it could have been.
    pub trials: u32,
}

/// The fitted curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// α.
    pub intercept: f64,
    /// β, per nat of amplitude.
    pub slope: f64,
}

impl Detection {
    /// P_d at log-amplitude `log_amplitude`, within [`BOUNDS`].
    pub fn probability(&self, log_amplitude: f64) -> f64 {
        logistic(self.intercept + self.slope * log_amplitude).clamp(BOUNDS.0, BOUNDS.1)
    }

    /// The maximum-likelihood curve for `records` (Newton's method on the binomial
    /// log-likelihood with a small ridge), or `None` with fewer than 30 trials in all. A
    /// negative slope (weak echoes heard more often than strong ones, which the front end cannot
    /// do) is refitted as a constant.
    pub fn fit(records: &[Trials]) -> Option<Self> {
        let total: u32 = records.iter().map(|r| r.trials).sum();
        if total < MIN_TRIALS {
            return None;
        }
        let fitted = newton(records, true);
        Some(if fitted.slope >= 0.0 { fitted } else { newton(records, false) })
    }
}

fn logistic(z: f64) -> f64 {
    1.0 / (1.0 + (-z).exp())
}

/// Newton's method for the ridge-penalised logistic fit; `with_slope` false fits α alone.
fn newton(records: &[Trials], with_slope: bool) -> Detection {
    let (mut a, mut b) = (0.0_f64, 0.0_f64);
    for _ in 0..50 {
        // Gradient g and Hessian H of the negative log-likelihood plus the ridge.
        let (mut ga, mut gb, mut haa, mut hab, mut hbb) = (RIDGE * a, RIDGE * b, RIDGE, 0.0, RIDGE);
        for r in records {
            let p = logistic(a + b * r.log_amplitude);
            let (k, m, l) = (r.hits as f64, r.trials as f64, r.log_amplitude);
            let w = m * p * (1.0 - p);
            ga += m * p - k;
            gb += (m * p - k) * l;
            haa += w;
            hab += w * l;
            hbb += w * l * l;
        }
        let (da, db) = if with_slope {
            let det = haa * hbb - hab * hab;
            ((hbb * ga - hab * gb) / det, (haa * gb - hab * ga) / det)
        } else {
            (ga / haa, 0.0)
        };
        a -= da;
        b -= db;
        if da.abs() + db.abs() < 1e-10 {
            break;
        }
    }
    Detection { intercept: a, slope: b }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Trials drawn at their expected counts from a known curve give it back.
    #[test]
    fn the_fit_recovers_the_curve_that_made_the_trials() {
        let truth = Detection { intercept: 2.5, slope: 0.8 };
        let records: Vec<Trials> = (0..12)
            .map(|k| {
                let l = -4.0 + 0.35 * k as f64;
                let p = 1.0 / (1.0 + (-(truth.intercept + truth.slope * l)).exp());
                Trials { log_amplitude: l, hits: (p * 10_000.0).round() as u32, trials: 10_000 }
            })
            .collect();
        let fit = Detection::fit(&records).unwrap();
        assert!((fit.intercept - truth.intercept).abs() < 0.01 && (fit.slope - truth.slope).abs() < 0.01, "{fit:?}");
    }

    /// With every trial a hit the likelihood has no maximum; the ridge keeps the curve finite
    /// and the bound caps it.
    #[test]
    fn all_hits_give_the_upper_bound_not_an_infinite_curve() {
        let records = [Trials { log_amplitude: -1.0, hits: 40, trials: 40 }, Trials { log_amplitude: -0.2, hits: 25, trials: 25 }];
        let fit = Detection::fit(&records).unwrap();
        assert!(fit.intercept.is_finite() && fit.slope.is_finite());
        assert_eq!(fit.probability(-1.0), BOUNDS.1);
    }

    /// Weak echoes heard more often than strong ones are no curve the front end makes: the
    /// fit falls back to the constant rate.
    #[test]
    fn a_falling_curve_is_refitted_as_the_constant_rate() {
        let records = [Trials { log_amplitude: -3.0, hits: 45, trials: 50 }, Trials { log_amplitude: -0.5, hits: 25, trials: 50 }];
        let fit = Detection::fit(&records).unwrap();
        assert_eq!(fit.slope, 0.0);
        assert!((fit.probability(-2.0) - 0.7).abs() < 0.01, "{fit:?}");
    }

    #[test]
    fn too_few_trials_fit_nothing() {
        assert_eq!(Detection::fit(&[Trials { log_amplitude: -1.0, hits: 10, trials: 29 }]), None);
    }
}

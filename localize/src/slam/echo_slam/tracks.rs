//! Tracks: what an echo can come from, as the sequential pass believes it.
//!
//! A *point* track is a virtual reflector at p along the pipe: its echo at pose x lies at
//! |p − x|. A *static* track is an echo at a fixed distance c. By the geometry of plane waves in
//! a 1-D network (see [`super`]) every echo is one or the other, whatever its order: a point
//! when its path's first and last reflections lie on the same side of the robot, a static when
//! they lie on opposite sides.
//!
//! An echo nothing explains is *born* as a tentative group of three interpretations — a point
//! ahead at x + ξ, a point behind at x − ξ, a static at ξ — of which the next poses confirm at
//! most one. A track the robot has moved away from without hearing it again for
//! `max_misses` predicted poses retires.

/// What a track is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackKind {
    /// A virtual reflector at a position: ξ = |p − x|.
    Point,
    /// An echo at a fixed distance: ξ = c.
    Static,
}

/// Where a track came from, which decides what confirms it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Origin {
    /// Known in advance (the start reflector): confirmed from the start.
    Known,
    /// Born from an unexplained echo as one of three interpretations: confirmed by
    /// `confirm_hits` echoes over `confirm_motion_m` of motion.
    Birth,
    /// The mirror of a point track the robot crossed a reflector in front of (see
    /// [`Track::mirror`]): confirmed by its first echo.
    Mirror,
}

/// A track of one hypothesis.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// Unique id across the run (shared by a track's copies in descendant hypotheses).
    pub id: u32,
    /// Point or static.
    pub kind: TrackKind,
    /// Point: position p, m. Static: distance c, m.
    pub value: f64,
    /// Information (1/variance) of `value`, 1/m².
    pub info: f64,
    /// Echoes observed.
    pub n_obs: u32,
    /// Poses at which it was predicted within range.
    pub predicted: u32,
    /// Poses at which it was heard.
    pub hits: u32,
    /// Predicted poses since it was last heard.
    pub misses_in_row: u32,
    /// The pose it was born at and the robot's position there.
    pub born: (usize, f64),
    /// The tentative group it belongs to; `None` once confirmed.
    pub group: Option<u32>,
    /// Mean log-amplitude of its echoes from the side it was last heard from.
    pub log_amplitude: f64,
    /// Echoes in that mean: 0 when the amplitude to expect is unknown (a known reflector not
    /// yet heard, a mirror, a point about to be heard from its other side, or any track after
    /// the robot crossed a reflector).
    pub amplitude_samples: u32,
    /// The distance at which it was last heard, m.
    pub last_distance_m: f64,
    /// The side (+1 ahead, −1 behind) it was last heard from; 0 before it is heard.
    pub side_heard: f64,
    /// Where it came from.
    pub origin: Origin,
    /// The probability that its echo path exists: while tentative, the prior it was born
    /// with; once confirmed, 1 when last heard, lowered by each miss (see [`Track::miss`]).
    pub existence: f64,
}

impl Track {
    /// A confirmed point track known in advance: a reflector at `p_m` with standard deviation
    /// `sigma_m`, not yet heard (the route's start, where the robot enters).
    pub fn known(id: u32, p_m: f64, sigma_m: f64) -> Self {
        Track {
            id,
            kind: TrackKind::Point,
            value: p_m,
            info: 1.0 / (sigma_m * sigma_m),
            n_obs: 0,
            predicted: 0,
            hits: 0,
            misses_in_row: 0,
            born: (0, p_m),
            group: None,
            log_amplitude: 0.0,
            amplitude_samples: 0,
            last_distance_m: 0.0,
            side_heard: 0.0,
            origin: Origin::Known,
            existence: 1.0,
        }
    }

    /// A tentative track of `group`, born at pose `t` (robot at `x`) from an echo at distance
    /// `d` with amplitude `a` and noise `sigma_z`, interpreted as `kind` (a point at
    /// x + `sign`·d, or a static), that exists with prior probability `existence`.
    #[allow(clippy::too_many_arguments)]
    pub fn tentative(
        id: u32,
        group: u32,
        kind: TrackKind,
        sign: f64,
        t: usize,
        x: f64,
        d: f64,
        a: f64,
        sigma_z: f64,
        existence: f64,
    ) -> Self {
        let value = match kind {
            TrackKind::Point => x + sign * d,
            TrackKind::Static => d,
        };
        Track {
            id,
            kind,
            value,
            info: 1.0 / (sigma_z * sigma_z),
            n_obs: 1,
            predicted: 1,
            hits: 1,
            misses_in_row: 0,
            born: (t, x),
            group: Some(group),
            log_amplitude: a.max(1e-6).ln(),
            amplitude_samples: 1,
            last_distance_m: d,
            side_heard: if kind == TrackKind::Point { sign } else { 0.0 },
            origin: Origin::Birth,
            existence,
        }
    }

    /// The mirror of point track `far` in reflector `near`, born when the robot, at pose `t`,
    /// crosses `near` (position m, seen from the side `far` lay beyond): a tentative point at
    /// 2m − p of its own `group`.
    ///
    /// A point p beyond a junction at m may be the far end of the junction's lateral, of
    /// length l = |p − m|. Once the robot crosses m, that echo's path runs back to m and into
    /// the lateral: its virtual point jumps to m − (p − m) = 2m − p, on the other side. Without
    /// the mirror, the true trajectory would have to explain the jumped echo by a birth, while
    /// a trajectory shifted on by l explains it (and the junction's own echo) with the tracks
    /// it already has — the lateral-ghost shift. The mirror has no static sibling (its
    /// position differs from any static's prediction), so its first echo confirms it.
    pub fn mirror(id: u32, group: u32, t: usize, far: &Track, near: &Track, width_sigma_m: f64, existence: f64) -> Self {
        // The mirror doubles the crossed reflector's error; its width hides where the wave
        // turns into the lateral.
        let variance = far.info.recip() + 4.0 * near.info.recip() + width_sigma_m * width_sigma_m;
        Track {
            id,
            kind: TrackKind::Point,
            value: 2.0 * near.value - far.value,
            info: variance.recip(),
            n_obs: 0,
            predicted: 0,
            hits: 0,
            misses_in_row: 0,
            born: (t, near.value),
            group: Some(group),
            log_amplitude: far.log_amplitude,
            amplitude_samples: 0,
            last_distance_m: far.last_distance_m,
            side_heard: 0.0,
            origin: Origin::Mirror,
            existence,
        }
    }

    /// Whether a tentative track has the evidence that confirms it, at robot position `x`.
    pub fn ready(&self, x: f64, confirm_hits: u32, confirm_motion_m: f64) -> bool {
        match self.origin {
            Origin::Known => true,
            Origin::Birth => self.hits >= confirm_hits && (x - self.born.1).abs() >= confirm_motion_m,
            Origin::Mirror => self.hits >= 1,
        }
    }

    /// The echo distance predicted at robot position `x`, and the side (+1 ahead, −1 behind,
    /// 0 for a static).
    pub fn predict(&self, x: f64) -> (f64, f64) {
        match self.kind {
            TrackKind::Point => ((self.value - x).abs(), (self.value - x).signum()),
            TrackKind::Static => (self.value, 0.0),
        }
    }

    /// Whether the track is confirmed (heard at two poses whose interpretations differ).
    pub fn confirmed(&self) -> bool {
        self.group.is_none()
    }

    /// The standard deviation of the track's value, m.
    pub fn sigma(&self) -> f64 {
        self.info.recip().sqrt()
    }

    /// The uncertainty of the value as seen from robot position `x`: a point heard only from
    /// the other side is a reflector of finite extent crossed by the robot, whose echo comes
    /// from its near face (a blockage's) or with its end correction (a manhole's), so its
    /// virtual point on this side lies an unknown `width_sigma_m` away.
    pub fn variance_from(&self, x: f64, width_sigma_m: f64) -> f64 {
        let crossed = self.kind == TrackKind::Point && self.side_heard != 0.0 && (self.value - x).signum() != self.side_heard;
        self.info.recip() + if crossed { width_sigma_m * width_sigma_m } else { 0.0 }
    }

    /// Adds an observation: an echo at `d` with amplitude `a` and noise `sigma_z` heard from
    /// `x` (an information-form update of the value; heard from a new side, the value first
    /// loses the information the width hides).
    pub fn observe(&mut self, x: f64, d: f64, a: f64, sigma_z: f64, width_sigma_m: f64) {
        let side = if self.value - x >= 0.0 { 1.0 } else { -1.0 };
        let obs = match self.kind {
            TrackKind::Point => {
                if side != self.side_heard {
                    // The other face of a reflector reflects with another strength.
                    self.amplitude_samples = 0;
                }
                self.info = self.variance_from(x, width_sigma_m).recip();
                self.side_heard = side;
                x + side * d
            }
            TrackKind::Static => d,
        };
        let w = 1.0 / (sigma_z * sigma_z);
        self.value = (self.value * self.info + obs * w) / (self.info + w);
        self.info += w;
        let n = self.amplitude_samples as f64;
        self.log_amplitude = (self.log_amplitude * n + a.max(1e-6).ln()) / (n + 1.0);
        self.amplitude_samples += 1;
        self.n_obs += 1;
        self.last_distance_m = d;
        self.hits += 1;
        self.predicted += 1;
        self.misses_in_row = 0;
        if self.confirmed() {
            self.existence = 1.0;
        }
    }

    /// Confirms a tentative track: it has been heard where its interpretation predicted, so
    /// its echo path exists.
    pub fn confirm(&mut self) {
        self.group = None;
        self.existence = 1.0;
    }

    /// The probability that the track exists at the next pose, before it is heard or missed:
    /// a confirmed track's existence times the survival `survival` of echo paths from pose to
    /// pose; a tentative track's prior.
    pub fn prior_existence(&self, survival: f64) -> f64 {
        if self.confirmed() { self.existence * survival } else { self.existence }
    }

    /// Records a miss of a confirmed track: predicted within range but not heard. The
    /// existence follows Bayes' rule: with e its [`Track::prior_existence`] and `detection` the
    /// chance that an existing track is heard, e ← e(1 − P_d) / (1 − e·P_d). Echo paths end (a
    /// crossed reflector hides what lies beyond it, a static's reflectors no longer bracket the
    /// robot), so each miss makes the next likelier.
    pub fn miss(&mut self, detection: f64, survival: f64) {
        self.predicted += 1;
        self.misses_in_row += 1;
        let e = self.prior_existence(survival);
        self.existence = e * (1.0 - detection) / (1.0 - e * detection);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_track_follows_the_robot_past_its_reflector() {
        // Born ahead: the robot at 2 hears an echo at 5 → p = 7.
        let mut t = Track::tentative(1, 1, TrackKind::Point, 1.0, 0, 2.0, 5.0, 0.5, 0.1, 0.3);
        assert_eq!(t.predict(4.0), (3.0, 1.0));
        t.observe(4.0, 3.1, 0.5, 0.1, 0.3);
        assert!((t.sigma() - 0.1 / 2f64.sqrt()).abs() < 1e-12);
        assert!((t.value - 7.05).abs() < 1e-12);
        // Past the reflector the echo comes from behind at the same position, known to its width.
        let (d, side) = t.predict(9.0);
        assert!((d - 1.95).abs() < 1e-12 && side == -1.0);
        assert!((t.variance_from(9.0, 0.3) - (t.sigma().powi(2) + 0.09)).abs() < 1e-12);
        assert!((t.variance_from(6.0, 0.3) - t.sigma().powi(2)).abs() < 1e-15);
        let s = Track::tentative(2, 1, TrackKind::Static, 0.0, 0, 2.0, 5.0, 0.5, 0.1, 0.3);
        assert_eq!(s.predict(30.0), (5.0, 0.0));
        assert_eq!(t.last_distance_m, 3.1);
    }

    #[test]
    fn a_mirror_lies_as_far_behind_the_crossed_reflector_as_its_point_lay_beyond() {
        // A junction at 11 ± 0.05 and a far end at 13 ± 0.1 heard before it: the mirror is
        // at 9, with the junction's error doubled and the width added.
        let near = Track::known(1, 11.0, 0.05);
        let far = Track::known(2, 13.0, 0.1);
        let m = Track::mirror(3, 7, 4, &far, &near, 0.3, 0.5);
        assert!((m.value - 9.0).abs() < 1e-12);
        assert!((m.sigma().powi(2) - (0.01 + 4.0 * 0.0025 + 0.09)).abs() < 1e-12);
        assert_eq!((m.predict(12.0), m.group, m.confirmed()), ((3.0, -1.0), Some(7), false));
        // Its first echo confirms it; a birth needs three and motion.
        assert!(!m.ready(12.0, 3, 0.3));
        let mut heard = m.clone();
        heard.observe(12.0, 3.05, 0.2, 0.05, 0.3);
        assert!(heard.ready(12.0, 3, 0.3));
        let born = Track::tentative(4, 8, TrackKind::Point, -1.0, 4, 12.0, 3.0, 0.2, 0.05, 0.3);
        assert!(!born.ready(12.0, 3, 0.3));
    }

    #[test]
    fn the_existence_of_a_missed_track_is_the_survival_models_posterior() {
        // A track heard at pose 0 survives each step with probability ps and, while it
        // exists, is heard with probability pd. The chance of k misses in a row, enumerated
        // over the step after which it died (or never), must equal the product of the
        // predictive miss probabilities 1 − ps·e·pd the filter charges, e updated by Bayes.
        let (pd, ps) = (0.8, 0.9);
        let mut t = Track::known(1, 5.0, 0.1);
        t.observe(0.0, 5.0, 0.2, 0.02, 0.3);
        assert_eq!(t.existence, 1.0);
        let mut product = 1.0;
        for k in 1..=6_i32 {
            product *= 1.0 - ps * t.existence * pd;
            t.miss(pd, ps);
            let enumerated: f64 =
                (0..k).map(|j| ps.powi(j) * (1.0 - ps) * (1.0 - pd).powi(j)).sum::<f64>() + ps.powi(k) * (1.0 - pd).powi(k);
            assert!((product - enumerated).abs() < 1e-12, "{k} misses: {product} vs {enumerated}");
        }
        assert!(t.existence < 0.01);
        // Heard again, it exists.
        t.observe(1.0, 4.0, 0.2, 0.02, 0.3);
        assert_eq!(t.existence, 1.0);
    }

    #[test]
    fn a_tracks_amplitude_is_learnt_per_side_of_its_reflector() {
        let mut t = Track::tentative(1, 1, TrackKind::Point, 1.0, 0, 2.0, 5.0, 0.4, 0.1, 0.3);
        t.observe(3.0, 4.0, 0.1, 0.1, 0.3);
        assert_eq!(t.amplitude_samples, 2);
        assert!((t.log_amplitude - (0.4f64.ln() + 0.1f64.ln()) / 2.0).abs() < 1e-12);
        // From the far side its other face answers: the mean starts again.
        t.observe(9.0, 2.0, 0.7, 0.1, 0.3);
        assert_eq!(t.amplitude_samples, 1);
        assert!((t.log_amplitude - 0.7f64.ln()).abs() < 1e-12);
    }
}

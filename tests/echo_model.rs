//! The echo model echo-slam rests on, against the simulator's own arrivals: while the robot
//! stays between the same reflectors, every arrival of every order is a *point* (its distance
//! |p − x| for a fixed virtual point p ahead or behind) or a *static* (a constant distance),
//! exactly. So an echo born at x as echo-slam's three interpretations (a point ahead at x + ξ,
//! one behind at x − ξ, a static at ξ) has one interpretation that predicts the same path's
//! distance at every other position up to the next reflector. Checked on the shipped layouts
//! and on generated layouts of every family, with the simulator's path enumeration as the
//! oracle (it knows nothing of points and statics: it sums legs between scatterers).

use localize::dataset::truth::{Arrival, ArrivalKind};
use localize::slam::echo_slam::tracks::{Track, TrackKind};
use sim::acoustics::synthesizer::Synthesizer;
use sim::network::Route;
use sim::network::generate::{Family, GeneratorSettings};
use sim::scenario::Scenario;
use std::path::Path;

/// How far the robot moves between the two positions compared, m: less than half the
/// spacing of any two arrivals of one path (a joint's two faces lie a few centimetres apart).
const STEP_M: f64 = 0.004;

/// Distances agree to this (the arrivals' delays are exact sums of legs), m.
const SAME_M: f64 = 1e-6;

/// Arrivals weaker than this (relative to the direct sound) are left out: near the
/// enumeration's amplitude floor a path can be listed at one position and not at the next.
const STRONG: f64 = 1e-2;

/// Positions to compare at: the middle of each gap of at least 2 m between the route's
/// scatterers (features, joints and bends), so that no reflector lies within a metre.
fn quiet_positions(sc: &Scenario, route: &Route) -> Vec<f64> {
    let map = route.map(&sc.network);
    let mut at: Vec<f64> = map.positions_m().into_iter().chain(map.minor_m.iter().copied()).collect();
    at.sort_by(f64::total_cmp);
    at.windows(2).filter(|w| w[1] - w[0] >= 2.0).map(|w| 0.5 * (w[0] + w[1])).collect()
}

/// The arrival at the next position through the same scatterers, nearest in distance within
/// two steps. Paths of one delay through the same scatterers are folded into one arrival (a
/// static echo goes round both ways) and listed under any one of their orders, so the
/// scatterers are compared as a multiset.
fn same_path<'a>(a: &Arrival, next: &'a [Arrival]) -> Option<&'a Arrival> {
    let ka = scatterers(&a.path);
    next.iter()
        .filter(|b| (b.distance_m - a.distance_m).abs() <= 2.0 * STEP_M + SAME_M && scatterers(&b.path) == ka)
        .min_by(|b, c| (b.distance_m - a.distance_m).abs().total_cmp(&(c.distance_m - a.distance_m).abs()))
}

/// A path's scatterers, sorted.
fn scatterers(path: &[std::sync::Arc<str>]) -> Vec<&str> {
    let mut k: Vec<&str> = path.iter().map(|s| &**s).collect();
    k.sort_unstable();
    k
}

/// Checks every strong arrival at each quiet position of `sc` against the same path one step
/// on; returns how many were points and how many statics.
fn check(name: &str, sc: &Scenario) -> (usize, usize) {
    let route = sc.network.default_route().expect("the layout has a route");
    let settings = sc.synthesis.clone().into_inner().check(name).expect("the layout's synthesis settings are valid");
    let quiet = quiet_positions(sc, &route);
    let synth = Synthesizer::new(&sc.network, route, settings);
    let (mut points, mut statics) = (0, 0);
    for x in quiet {
        let here = synth.impulse_response(x).expect("a position on the route").arrivals;
        let next = synth.impulse_response(x + STEP_M).expect("a position on the route").arrivals;
        for a in here.iter().filter(|a| a.amplitude.abs() >= STRONG && a.distance_m > 0.0) {
            let b = same_path(a, &next).unwrap_or_else(|| panic!("{name}, x = {x}: {a:?} is not heard {STEP_M} m on"));
            let born = |kind, sign| Track::tentative(1, 1, kind, sign, 0, x, a.distance_m, 1.0, 0.01, 0.3);
            let fits: Vec<(TrackKind, f64)> = [(TrackKind::Point, 1.0), (TrackKind::Point, -1.0), (TrackKind::Static, 0.0)]
                .into_iter()
                .filter(|&(kind, sign)| (born(kind, sign).predict(x + STEP_M).0 - b.distance_m).abs() < SAME_M)
                .collect();
            assert_eq!(fits.len(), 1, "{name}, x = {x}: {a:?} → {} m is no point or static", b.distance_m);
            let is_static = fits[0].0 == TrackKind::Static;
            // The labels agree: a first-order echo, a lateral's far end and a detour copy move
            // with the robot; the paper's static echo does not.
            match a.kind {
                ArrivalKind::FirstOrder | ArrivalKind::LateralEnd | ArrivalKind::LateralDetour => {
                    assert!(!is_static, "{name}, x = {x}: {a:?} does not move")
                }
                ArrivalKind::SecondOrder => assert_eq!(is_static, a.is_static, "{name}, x = {x}: {a:?}"),
                ArrivalKind::HigherOrder => {}
            }
            if is_static {
                statics += 1;
            } else {
                points += 1;
            }
        }
    }
    (points, statics)
}

#[test]
fn every_arrival_of_every_order_is_a_point_or_a_static_on_the_shipped_layouts() {
    for name in sim::network::shipped::names() {
        let sc = Scenario::from_toml(sim::network::shipped::text(name).unwrap(), name, Path::new(".")).unwrap();
        let (points, statics) = check(name, &sc);
        eprintln!("{name}: {points} points, {statics} statics");
        assert!(points >= 20 && statics >= 5, "{name}: only {points} points and {statics} statics checked");
    }
}

#[test]
fn every_arrival_of_every_order_is_a_point_or_a_static_on_generated_layouts() {
    for family in Family::ALL {
        let generator = GeneratorSettings { family, ..GeneratorSettings::default() }.check().unwrap();
        for index in 0..2 {
            let g = generator.generate(7, index);
            let name = format!("{} layout {index}", family.name());
            let sc = Scenario::from_toml(&g.text, &name, Path::new(".")).unwrap();
            let (points, statics) = check(&name, &sc);
            eprintln!("{name}: {points} points, {statics} statics");
            assert!(points >= 20 && statics >= 5, "{name}: only {points} points and {statics} statics checked");
        }
    }
}

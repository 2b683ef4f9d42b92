//! Labels against the samples they describe: the arrivals `truth.json` lists are where the
//! rendered impulse response has its peaks, in both synthesis methods.

use localize::dataset::truth::{Arrival, ArrivalKind};
use sim::acoustics::settings::SynthesisMethod;
use sim::acoustics::synthesizer::{ImpulseResponse, Synthesizer};
use sim::scenario::Scenario;
use std::path::Path;

/// A 40 m main from a manhole to a closed end with a 0.3 m blockage (half the area open) at
/// 12 m and a 4 m lateral at 28 m; no wall loss, so amplitudes are the closed forms.
const LAYOUT: &str = r#"
    [medium]
    speed_of_sound_mps = 343.0
    [synthesis]
    max_order = 6
    amplitude_floor = 1e-4
    duration_s = 0.3
    [[nodes]]
    id = "MH"
    kind = "manhole"
    [[nodes]]
    id = "T"
    kind = "junction"
    [[nodes]]
    id = "E"
    kind = "closed_end"
    [[nodes]]
    id = "L"
    kind = "closed_end"
    [[pipes]]
    id = "a"
    from = "MH"
    to = "T"
    length_m = 28.0
    loss_multiplier = 0.0
    [[pipes.features]]
    kind = "blockage"
    at_m = 12.0
    length_m = 0.3
    open_area_ratio = 0.5
    [[pipes]]
    id = "b"
    from = "T"
    to = "E"
    length_m = 12.0
    loss_multiplier = 0.0
    [[pipes]]
    id = "lat"
    from = "T"
    to = "L"
    length_m = 4.0
    loss_multiplier = 0.0
    [route]
    pipes = ["a", "b"]
"#;

fn response(method: SynthesisMethod, x_m: f64) -> (ImpulseResponse, f64) {
    let net = Scenario::from_toml(LAYOUT, "<test>", Path::new(".")).unwrap();
    let mut s = net.synthesis.clone().into_inner();
    s.method = method;
    let fs = f64::from(s.sample_rate_hz);
    let synth = Synthesizer::new(&net.network, net.network.default_route().unwrap(), s.check("<test>").unwrap());
    (synth.impulse_response(x_m).unwrap(), fs)
}

/// Indices of the local extremes of |h| above `floor`.
fn peaks(h: &[f64], floor: f64) -> Vec<usize> {
    (1..h.len() - 1).filter(|&i| h[i].abs() >= floor && h[i].abs() >= h[i - 1].abs() && h[i].abs() > h[i + 1].abs()).collect()
}

/// Labels at least `floor` strong with no other label of a tenth their strength within four
/// samples (a lone peak; closer ones merge in a band-limited response), within 25 m: farther,
/// paths of more reflections than `max_order` (unlabelled, but in the exact response) overlap.
fn isolated(arrivals: &[Arrival], fs: f64, floor: f64) -> Vec<&Arrival> {
    arrivals
        .iter()
        .filter(|a| a.amplitude.abs() >= floor && a.distance_m < 25.0)
        .filter(|a| {
            !arrivals
                .iter()
                .any(|b| !std::ptr::eq(*a, b) && b.amplitude.abs() >= 0.1 * a.amplitude.abs() && ((a.delay_s - b.delay_s) * fs).abs() < 4.0)
        })
        .collect()
}

#[test]
fn every_strong_label_has_its_peak_within_a_sample_and_every_strong_peak_is_labelled() {
    for method in [SynthesisMethod::Paths, SynthesisMethod::Exact] {
        for x in [3.0, 20.0] {
            let (ir, fs) = response(method, x);
            let h = ir.causal();
            let p = peaks(h, 0.01);
            let lone = isolated(&ir.arrivals, fs, 0.05);
            assert!(lone.len() >= 4, "{method:?} x = {x}: {} lone labels", lone.len());
            for a in &lone {
                // A band-limited pulse between samples peaks lower than its amplitude (0.64 of
                // it half-way).
                let at = a.delay_s * fs;
                let near = p.iter().find(|&&i| (i as f64 - at).abs() <= 1.0 && h[i].abs() >= 0.25 * a.amplitude.abs());
                assert!(near.is_some(), "{method:?} x = {x}: no peak within a sample of {a:?}");
                let i = *near.unwrap_or(&0);
                assert_eq!(h[i].signum(), a.amplitude.signum(), "{method:?} x = {x}: sign at {a:?}");
            }
            // The strongest peaks (well above the band-limited ringing) are each labelled.
            let strongest = p.iter().fold(0.0_f64, |m, &i| m.max(h[i].abs()));
            for &i in p.iter().filter(|&&i| h[i].abs() >= 0.25 * strongest && (i as f64) < 50.0 / 343.0 * fs) {
                let labelled = ir.arrivals.iter().any(|a| a.amplitude.abs() >= 0.02 && (a.delay_s * fs - i as f64).abs() <= 1.0);
                assert!(labelled, "{method:?} x = {x}: the peak {} at sample {i} has no label", h[i]);
            }
        }
    }
}

#[test]
fn a_blockage_echoes_from_both_faces_and_a_static_echo_is_one_arrival_of_two_paths() {
    let (ir, _) = response(SynthesisMethod::Paths, 3.0);
    let c = 343.0;
    // Robot at 3 m: the blockage's faces at 11.85 and 12.15 m, r = (2 − 1)/(2 + 1) = 1/3, far
    // face −r(1 − r²) = −8/27.
    let at = |d: f64| ir.arrivals.iter().filter(|a| a.order == 1 && (a.distance_m - d).abs() < 1e-9).collect::<Vec<_>>();
    let (near, far) = (at(8.85), at(9.15));
    assert_eq!((near.len(), far.len()), (1, 1), "{:?}", ir.arrivals.iter().filter(|a| a.order == 1).collect::<Vec<_>>());
    assert!((near[0].amplitude - 1.0 / 3.0).abs() < 1e-9 && (far[0].amplitude + 8.0 / 27.0).abs() < 1e-9);
    assert!(((far[0].delay_s - near[0].delay_s) - 2.0 * 0.3 / c).abs() < 1e-12);
    // The sound that bounces once more inside the blockage leaves it one round trip later,
    // r² weaker.
    let again = at(9.45);
    assert!(again.len() == 1 && (again[0].amplitude + 8.0 / 243.0).abs() < 1e-9, "{again:?}");
    // Between the manhole (3 m behind, plus its end correction) and the blockage (ahead): a
    // static echo from each face (and from each bounce inside, r² weaker each), each arriving
    // both ways round, folded into one.
    let statics: Vec<&Arrival> =
        ir.arrivals.iter().filter(|a| a.is_static && a.order == 2 && a.path.iter().any(|p| &**p == "a.blockage1")).collect();
    assert!(statics.len() >= 3, "{statics:?}");
    assert!(statics[1..].windows(2).all(|w| (w[1].amplitude / w[0].amplitude - 1.0 / 9.0).abs() < 1e-9), "{statics:?}");
    for s in &statics {
        assert_eq!((s.multiplicity, s.kind), (2, ArrivalKind::SecondOrder), "{s:?}");
        assert!(s.path.iter().any(|p| &**p == "MH") && s.path.iter().any(|p| &**p == "a.blockage1"));
    }
    assert!(statics.windows(2).all(|w| ((w[1].distance_m - w[0].distance_m) - 0.3).abs() < 1e-9), "{statics:?}");
    // Folded amplitude: twice −0.969·(1/3) for the near face.
    let mh = ir.arrivals.iter().find(|a| a.order == 1 && a.path[0].as_ref() == "MH").map(|a| a.amplitude).unwrap_or(0.0);
    assert!((statics[0].amplitude - 2.0 * mh / 3.0).abs() < 1e-9, "{} vs {}", statics[0].amplitude, 2.0 * mh / 3.0);
    // No two arrivals share a delay and reflectors.
    for (i, a) in ir.arrivals.iter().enumerate() {
        let mut ka = a.path.clone();
        ka.sort();
        for b in &ir.arrivals[i + 1..] {
            let mut kb = b.path.clone();
            kb.sort();
            assert!(!((a.delay_s - b.delay_s).abs() < 1e-9 && a.order == b.order && ka == kb), "{a:?} twice");
        }
    }
    // A detour through the lateral is its own kind, never static.
    let detours: Vec<&Arrival> = ir.arrivals.iter().filter(|a| a.kind == ArrivalKind::LateralDetour).collect();
    assert!(!detours.is_empty() && detours.iter().all(|a| !a.is_static && a.path.iter().any(|p| &**p == "L")));
}

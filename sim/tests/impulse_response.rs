//! Closed-form echoes against the path synthesizer and its renderer, and against the exact
//! solver (docs/physics.md).

use localize::dataset::truth::ArrivalKind;
use realfft::RealFftPlanner;
use rustfft::num_complex::Complex64;
use sim::acoustics::attenuation::WallLoss;
use sim::acoustics::settings::SynthesisMethod;
use sim::acoustics::synthesizer::Synthesizer;
use sim::scenario::Scenario;
use std::path::Path;

fn net(text: &str) -> Scenario {
    Scenario::from_toml(text, "<test>", Path::new(".")).unwrap()
}

/// |H(f)| of a sampled response by a direct DFT at one frequency.
fn dft_at(h: &[f64], f: f64, fs: f64) -> Complex64 {
    h.iter().enumerate().map(|(n, &v)| v * Complex64::from_polar(1.0, -2.0 * std::f64::consts::PI * f * n as f64 / fs)).sum()
}

/// A 20 m pipe: closed end A, anechoic end B (reflection 0); robot `x` m from A.
fn closed_end_pipe(loss: f64, extra: &str) -> String {
    format!(
        r#"
        [medium]
        speed_of_sound_mps = 343.0
        [synthesis]
        reference_frequency_hz = 1000.0
        {extra}
        [[nodes]]
        id = "A"
        kind = "closed_end"
        [[nodes]]
        id = "B"
        kind = "open_end"
        reflection = 0.0
        [[pipes]]
        id = "p"
        from = "A"
        to = "B"
        length_m = 20.0
        loss_multiplier = {loss}
        "#
    )
}

#[test]
fn closed_end_gives_one_echo_at_2l_over_c_with_amplitude_exp_minus_2_alpha_l() {
    let n = net(&closed_end_pipe(1.0, ""));
    let synth = Synthesizer::new(&n.network, n.network.default_route().unwrap(), n.synthesis.clone());
    let l = 10.0;
    let ir = synth.impulse_response(l).unwrap();
    assert_eq!(ir.arrivals.len(), 1, "{:?}", ir.arrivals);
    let a = &ir.arrivals[0];
    assert!((a.delay_s - 2.0 * l / 343.0).abs() < 1e-12);
    assert!((a.distance_m - l).abs() < 1e-9);
    let wall = WallLoss::new(&n.network.medium);
    let expected = (-2.0 * wall.np_per_m(1000.0, 0.15) * l).exp();
    assert!((a.amplitude - expected).abs() < 1e-12, "{} vs {expected}", a.amplitude);
    assert_eq!(a.kind, ArrivalKind::FirstOrder);
    // The rendered response carries the same loss at 1 kHz (docs/physics.md §3: 0.780 by hand).
    let h = dft_at(ir.causal(), 1000.0, 16000.0).norm();
    assert!((h - expected).abs() / expected < 0.01, "|H(1 kHz)| = {h}, expected {expected}");
    // And the loss grows with frequency as √f.
    let h400 = dft_at(ir.causal(), 400.0, 16000.0).norm();
    let e400 = (-2.0 * wall.np_per_m(400.0, 0.15) * l).exp();
    assert!((h400 - e400).abs() / e400 < 0.01, "|H(400 Hz)| = {h400}, expected {e400}");
}

#[test]
fn equal_area_tee_echoes_minus_one_third_and_four_ninths() {
    // c = 320 m/s at 16 kHz: 1 sample = 2 cm of path, so every delay below is a whole sample.
    let text = r#"
        [medium]
        speed_of_sound_mps = 320.0
        [[nodes]]
        id = "A"
        kind = "open_end"
        reflection = 0.0
        [[nodes]]
        id = "T"
        kind = "junction"
        [[nodes]]
        id = "B"
        kind = "open_end"
        reflection = 0.0
        [[nodes]]
        id = "E"
        kind = "closed_end"
        [[pipes]]
        id = "main1"
        from = "A"
        to = "T"
        length_m = 30.0
        loss_multiplier = 0.0
        [[pipes]]
        id = "main2"
        from = "T"
        to = "B"
        length_m = 50.0
        loss_multiplier = 0.0
        [[pipes]]
        id = "lat"
        from = "T"
        to = "E"
        length_m = 5.0
        loss_multiplier = 0.0
        [route]
        from = "A"
        to = "B"
    "#;
    let n = net(text);
    let synth = Synthesizer::new(&n.network, n.network.default_route().unwrap(), n.synthesis.clone());
    let ir = synth.impulse_response(20.0).unwrap();
    let find = |d: f64| ir.arrivals.iter().filter(|a| (a.distance_m - d).abs() < 1e-9).map(|a| a.amplitude).sum::<f64>();
    assert!((find(10.0) + 1.0 / 3.0).abs() < 1e-12);
    assert!((find(15.0) - 4.0 / 9.0).abs() < 1e-12);
    assert!((find(20.0) + 4.0 / 27.0).abs() < 1e-12);
    let kinds: Vec<_> = ir.arrivals.iter().take(3).map(|a| a.kind).collect();
    // The third goes round the lateral twice (end, junction, end): it moves with the robot
    // at a fixed offset, a lateral detour.
    assert_eq!(kinds, [ArrivalKind::FirstOrder, ArrivalKind::LateralEnd, ArrivalKind::LateralDetour]);
    // Rendered: on-grid delays give the amplitude at the sample (the kernel drops the
    // Nyquist bin, an error of 1/kernel_len).
    for (samples, amp) in [(1000, -1.0 / 3.0), (1500, 4.0 / 9.0), (2000, -4.0 / 27.0)] {
        assert!((ir.causal()[samples] - amp).abs() < 0.01, "sample {samples}: {} vs {amp}", ir.causal()[samples]);
    }
}

#[test]
fn fractional_delays_are_band_limited_not_rounded() {
    let n = net(&closed_end_pipe(0.0, ""));
    let synth = Synthesizer::new(&n.network, n.network.default_route().unwrap(), n.synthesis.clone());
    for x in [3.0123, 5.37, 7.777] {
        let ir = synth.impulse_response(x).unwrap();
        let true_delay = ir.arrivals[0].delay_s * 16000.0;
        // Band-limited interpolation by 64× spectral zero padding.
        let len = ir.causal().len();
        let up = 64;
        let mut planner = RealFftPlanner::<f64>::new();
        let mut spec = planner.plan_fft_forward(len).make_output_vec();
        planner.plan_fft_forward(len).process(&mut ir.causal().to_vec(), &mut spec).unwrap();
        let mut big = vec![Complex64::new(0.0, 0.0); len * up / 2 + 1];
        big[..spec.len()].copy_from_slice(&spec);
        let mut fine = vec![0.0; len * up];
        planner.plan_fft_inverse(len * up).process(&mut big, &mut fine).unwrap();
        let (imax, _) = fine.iter().enumerate().fold((0, f64::MIN), |b, (i, &v)| if v > b.1 { (i, v) } else { b });
        let peak = imax as f64 / up as f64;
        assert!((peak - true_delay).abs() < 0.1, "x = {x}: peak {peak} vs delay {true_delay}");
        // The nearest whole sample would be off by up to half a sample; this one is not rounded.
        assert!((ir.causal()[true_delay.round() as usize]).abs() < 1.0);
    }
}

#[test]
fn first_and_second_order_arrivals_agree_with_the_measurement_model() {
    // The shipped example, with the manholes' end correction (an extra 2·0.8216·a of path)
    // replaced by a plain coefficient, so that distances are exactly the map's.
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../networks/paper_example.toml")).unwrap();
    let n = net(&text.replace("kind = \"manhole\"", "kind = \"manhole\"\nreflection = -0.97"));
    let route = n.network.default_route().unwrap();
    let map = route.map(&n.network);
    let model = map.pipe_map();
    let synth = Synthesizer::new(&n.network, route, n.synthesis.clone());
    let tol = 1e-9;
    for x in [3.0, 10.0, 12.5, 20.0] {
        let ir = synth.impulse_response(x).unwrap();
        let got = |pred: &dyn Fn(&localize::dataset::truth::Arrival) -> bool| {
            let mut v: Vec<f64> = ir.arrivals.iter().filter(|a| pred(a)).map(|a| a.distance_m).collect();
            v.sort_by(f64::total_cmp);
            v.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
            v
        };
        let sorted = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v
        };
        let same = |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(p, q)| (p - q).abs() <= tol);
        let direct = got(&|a| a.kind == ArrivalKind::FirstOrder);
        assert!(same(&direct, &sorted(model.direct(x))), "x={x}: {direct:?} vs {:?}", model.direct(x));
        let lateral = got(&|a| a.kind == ArrivalKind::LateralEnd);
        assert!(same(&lateral, &sorted(model.lateral_far_ends(x))), "x={x}: {lateral:?}");
        let stat = got(&|a| a.is_static);
        assert!(same(&stat, &sorted(model.static_echoes(x))), "x={x}: {stat:?} vs {:?}", model.static_echoes(x));
    }
}

/// An isolated echo carries its closed-form amplitude in band, within 1 %, in both synthesis
/// methods: a closed end (R = 1) behind wall loss e^{−2α(f)l}, and a 0.3 m blockage of a fifth
/// the open area between anechoic ends, R = r(1 − e^{−2jkl})/(1 − r²e^{−2jkl}) with r = 2/3,
/// whose two faces' echoes lie 28 samples apart. The methods' peaks differ by a few per cent
/// (the exact solver tapers the spectrum above 80 % of Nyquist, the renderer's window rolls off
/// near Nyquist), which is out of band: the sensing band is 400–3000 Hz.
#[test]
fn isolated_echoes_match_their_closed_forms_in_band_in_both_methods() {
    let blockage = r#"
        [medium]
        speed_of_sound_mps = 343.0
        [synthesis]
        duration_s = 0.25
        [[nodes]]
        id = "A"
        kind = "open_end"
        reflection = 0.0
        [[nodes]]
        id = "B"
        kind = "open_end"
        reflection = 0.0
        [[pipes]]
        id = "p"
        from = "A"
        to = "B"
        length_m = 20.0
        loss_multiplier = 0.0
        features = [{ kind = "blockage", at_m = 12.0, open_area_ratio = 0.2, length_m = 0.3 }]
    "#;
    let (c, x, l_face) = (343.0, 4.0, 0.3);
    let r = (5.0 - 1.0) / (5.0 + 1.0);
    let blockage_closed_form = |f: f64| {
        let e = Complex64::from_polar(1.0, -4.0 * std::f64::consts::PI * f * l_face / c);
        (r * (1.0 - e) / (1.0 - r * r * e)).norm()
    };
    let loss = WallLoss::new(&net(&closed_end_pipe(1.0, "")).network.medium);
    let wall = |f: f64| (-2.0 * loss.np_per_m(f, 0.15) * 10.0).exp();
    let cases: [(String, f64, &dyn Fn(f64) -> f64); 2] =
        [(closed_end_pipe(1.0, "duration_s = 0.25"), 10.0, &wall), (blockage.to_string(), x, &blockage_closed_form)];
    for (text, at, closed_form) in cases {
        for method in [SynthesisMethod::Paths, SynthesisMethod::Exact] {
            let n = net(&text);
            let mut settings = n.synthesis.clone().into_inner();
            settings.method = method;
            let ir = Synthesizer::new(&n.network, n.network.default_route().unwrap(), settings.check("<test>").unwrap())
                .impulse_response(at)
                .unwrap();
            for f in [400.0, 800.0, 1500.0, 2200.0, 3000.0] {
                let (got, want) = (dft_at(ir.causal(), f, 16000.0).norm(), closed_form(f));
                assert!((got - want).abs() < 0.01 * want, "{method:?} at {at} m, {f} Hz: |H| = {got}, closed form {want}");
            }
        }
    }
}

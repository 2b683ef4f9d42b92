//! The exact frequency-domain solver against closed forms, physical laws and the path
//! synthesizer (docs/physics.md §8).

use realfft::RealFftPlanner;
use rustfft::num_complex::Complex64;
use sim::acoustics::exact_solver::ExactSolver;
use sim::acoustics::paths::{SearchLimits, enumerate};
use sim::acoustics::sensor_mode::{cut_on_hz, group_velocity_mps};
use sim::acoustics::settings::{SynthesisMethod, SynthesisSettings};
use sim::acoustics::synthesizer::Synthesizer;
use sim::scenario::Scenario;
use std::path::Path;

fn net(text: &str) -> Scenario {
    Scenario::from_toml(text, "<test>", Path::new(".")).unwrap()
}

fn synthesizer(n: &Scenario) -> Synthesizer<'_> {
    Synthesizer::new(&n.network, n.network.default_route().unwrap(), n.synthesis.clone())
}

/// max |a − b| / max |b| over the bins.
fn relative_error(a: &[Complex64], b: &[Complex64]) -> f64 {
    let scale = b.iter().map(|v| v.norm()).fold(0.0, f64::max);
    a.iter().zip(b).map(|(x, y)| (x - y).norm()).fold(0.0, f64::max) / scale
}

/// All paths up to `order` reflections, with no amplitude or length cut.
fn paths(s: &Synthesizer, x: f64, order: u32) -> Vec<sim::acoustics::paths::Path> {
    let on_route = vec![true; s.graph().segments.len()];
    let limits = SearchLimits { max_order: order, amplitude_floor: 1e-300, max_length_m: 1e9, reference_hz: 800.0, max_paths: u64::MAX };
    enumerate(s.graph(), s.site(x).unwrap(), &on_route, limits).unwrap()
}

const HEADER: &str = r#"
[medium]
speed_of_sound_mps = 343.0
[synthesis]
sample_rate_hz = 8000
duration_s = 0.25
"#;

/// A pipe of `length_m` from a closed end A to an anechoic end B, after `header`.
fn closed_to_anechoic(header: &str, length_m: f64) -> String {
    format!(
        r#"{header}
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
        length_m = {length_m}
        "#
    )
}

/// Networks with a single scatterer have a single path: the path sum is exact.
#[test]
fn single_feature_networks_agree_exactly_with_the_path_sum() {
    let closed_end = closed_to_anechoic(HEADER, 20.0);
    // A blockage (a frequency-dependent two-port) between two anechoic ends.
    let blockage = format!(
        r#"{HEADER}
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
        features = [{{ id = "K", kind = "blockage", at_m = 14.0, open_area_ratio = 0.4, length_m = 0.3 }}]
        "#
    );
    for text in [closed_end, blockage] {
        let n = net(&text);
        let s = synthesizer(&n);
        let solver = ExactSolver::new(s.graph(), 8000.0, 2000, 0);
        let site = s.site(6.0).unwrap();
        let p = paths(&s, 6.0, 6);
        assert_eq!(p.len(), 1);
        let err = relative_error(&solver.path_spectrum(&p), &solver.spectrum(site, site).unwrap());
        assert!(err < 1e-10, "relative error {err}");
    }
}

/// A T with a closed lateral between a closed and an open end: every order adds paths, and the
/// path sum converges geometrically to the exact solution.
#[test]
fn path_sum_converges_geometrically_to_the_exact_solution() {
    let text = format!(
        r#"{HEADER}
        [[nodes]]
        id = "A"
        kind = "closed_end"
        [[nodes]]
        id = "J"
        kind = "junction"
        [[nodes]]
        id = "L"
        kind = "closed_end"
        [[nodes]]
        id = "B"
        kind = "open_end"
        [[pipes]]
        id = "a"
        from = "A"
        to = "J"
        length_m = 6.0
        [[pipes]]
        id = "b"
        from = "J"
        to = "B"
        length_m = 9.0
        [[pipes]]
        id = "lat"
        from = "J"
        to = "L"
        length_m = 3.0
        [route]
        from = "A"
        to = "B"
        "#
    );
    let n = net(&text);
    let s = synthesizer(&n);
    let solver = ExactSolver::new(s.graph(), 8000.0, 2000, 0);
    let site = s.site(4.0).unwrap();
    let exact = solver.spectrum(site, site).unwrap();
    let errors: Vec<f64> = (1..=7).map(|k| relative_error(&solver.path_spectrum(&paths(&s, 4.0, k)), &exact)).collect();
    for w in errors.windows(2) {
        assert!(w[1] < 0.7 * w[0], "errors by order {errors:?}");
    }
    assert!(errors[6] < 2e-2 * errors[0], "errors by order {errors:?}");
}

/// Swapping source and receiver: p_B/Q_A = p_A/Q_B. With the solver's normalisation
/// s = Q·Z_c/2 at the source, H_AB·Z_A = H_BA·Z_B, i.e. H_AB/S_A = H_BA/S_B.
#[test]
fn transfer_functions_are_reciprocal() {
    let text = format!(
        r#"{HEADER}
        [[nodes]]
        id = "A"
        kind = "closed_end"
        [[nodes]]
        id = "J"
        kind = "junction"
        [[nodes]]
        id = "L"
        kind = "closed_end"
        [[nodes]]
        id = "B"
        kind = "manhole"
        [[pipes]]
        id = "a"
        from = "A"
        to = "J"
        length_m = 8.0
        diameter_m = 0.15
        features = [{{ id = "K", kind = "blockage", at_m = 5.0, open_area_ratio = 0.5, length_m = 0.2 }}]
        [[pipes]]
        id = "b"
        from = "J"
        to = "B"
        length_m = 6.0
        diameter_m = 0.3
        [[pipes]]
        id = "lat"
        from = "J"
        to = "L"
        length_m = 3.0
        diameter_m = 0.1
        [route]
        from = "A"
        to = "B"
        "#
    );
    let n = net(&text);
    let s = synthesizer(&n);
    let solver = ExactSolver::new(s.graph(), 8000.0, 2000, 0);
    let (a, b) = (s.site(3.0).unwrap(), s.site(11.0).unwrap());
    let (sa, sb) = (0.15f64.powi(2), 0.3f64.powi(2));
    let ab: Vec<Complex64> = solver.spectrum(a, b).unwrap().iter().map(|h| h / sa).collect();
    let ba: Vec<Complex64> = solver.spectrum(b, a).unwrap().iter().map(|h| h / sb).collect();
    let err = relative_error(&ab, &ba);
    assert!(err < 1e-10, "reciprocity error {err}");
    // And the relation is not trivially symmetric: the raw transfers differ by S_B/S_A = 4.
    let raw = relative_error(&solver.spectrum(a, b).unwrap(), &solver.spectrum(b, a).unwrap());
    assert!(raw > 0.5);
}

/// A closed–closed pipe of length L resonates at n·c/(2L).
#[test]
fn closed_closed_pipe_resonates_at_multiples_of_c_over_2l() {
    let text = r#"
        [medium]
        speed_of_sound_mps = 343.0
        [[nodes]]
        id = "A"
        kind = "closed_end"
        [[nodes]]
        id = "B"
        kind = "closed_end"
        [[pipes]]
        id = "p"
        from = "A"
        to = "B"
        length_m = 10.0
        loss_multiplier = 0.0
        "#;
    let n = net(text);
    let s = synthesizer(&n);
    // 1 s at 8 kHz: 1 Hz bins; the modes are 17.15 Hz apart.
    let solver = ExactSolver::new(s.graph(), 8000.0, 8000, 0);
    let site = s.site(1.3).unwrap();
    let h: Vec<f64> = solver.spectrum(site, site).unwrap().iter().map(|e| (e + 1.0).norm()).collect();
    let spacing = 343.0 / 20.0;
    let peak_at = |k: usize| h[k] > h[k - 1] && h[k] >= h[k + 1];
    let bin = solver.frequency_hz(1);
    let mut peaks = 0;
    for k in (100.0 / bin) as usize..(1000.0 / bin) as usize {
        if peak_at(k) {
            let f = solver.frequency_hz(k);
            let mode = (f / spacing).round();
            assert!((f - mode * spacing).abs() <= 1.5 * bin, "peak at {f} Hz, nearest mode {} Hz", mode * spacing);
            peaks += 1;
        }
    }
    // Every mode whose pressure at the robot, cos(nπx/L), is not near a node shows a peak.
    for m in 6..58 {
        let f = m as f64 * spacing;
        if (m as f64 * std::f64::consts::PI * 0.13).cos().abs() > 0.5 {
            let k = (f / bin).round() as usize;
            assert!((k - 2..=k + 2).any(peak_at), "no resonance near mode {m} ({f:.2} Hz)");
        }
    }
    assert!(peaks > 25);
}

/// The damped spectrum gives a causal response: before the first echo there is no energy
/// (below 1e-4 of the direct pulse's), and doubling the FFT length changes nothing.
#[test]
fn exact_response_is_causal_and_independent_of_the_fft_length() {
    let n = Scenario::from_file(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../networks/lab.toml"))).unwrap();
    let s = synthesizer(&n);
    let x = 12.0;
    let site = s.site(x).unwrap();
    let solver = ExactSolver::new(s.graph(), 16000.0, 8000, 0);
    let h = solver.impulse_response(site, 0.0).unwrap();
    // The direct pulse is the inverse transform of the taper: Parseval on the full spectrum.
    let taper = solver.taper();
    let nfft = solver.fft_len() as f64;
    let direct: f64 = (taper[0].powi(2) + 2.0 * taper[1..].iter().map(|w| w * w).sum::<f64>()) / (nfft * nfft);
    let first = s.impulse_response(x).unwrap().arrivals[0].delay_s;
    let guard = (0.003 * 16000.0) as usize;
    let before = (first * 16000.0) as usize - guard;
    let pre: f64 = h[..before].iter().map(|v| v * v).sum();
    assert!(pre < 1e-4 * direct, "pre-arrival energy {pre:e}, direct {direct:e}");
    let echoes: f64 = h.iter().map(|v| v * v).sum();
    assert!(echoes > 1e-2 * direct);
    let long = ExactSolver::new(s.graph(), 16000.0, 16000, 0).impulse_response(site, 0.0).unwrap();
    let diff = h.iter().zip(&long).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let peak = h.iter().map(|v| v.abs()).fold(0.0, f64::max);
    assert!(diff < 1e-3 * peak, "doubling N changed the response by {diff:e} (peak {peak:e})");
}

/// The rendered path response agrees with the exact one in the time domain once both carry the
/// same band taper: early on to the renderer's accuracy, and late (where high orders overlap)
/// better and better as the order grows.
#[test]
fn rendered_paths_converge_to_the_exact_response_on_the_lab_network() {
    let mut n = Scenario::from_file(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../networks/lab.toml"))).unwrap();
    n.synthesis = SynthesisSettings { duration_s: 0.25, ..n.synthesis.clone().into_inner() }.check("lab.toml").unwrap();
    let x = 9.0;
    let mut exact_settings = n.synthesis.clone().into_inner();
    exact_settings.method = SynthesisMethod::Exact;
    let exact = Synthesizer::new(&n.network, n.network.default_route().unwrap(), exact_settings.check("<test>").unwrap())
        .impulse_response(x)
        .unwrap()
        .samples;
    let window_error = |h: &[f64], r: std::ops::Range<usize>| {
        let num: f64 = exact[r.clone()].iter().zip(&h[r.clone()]).map(|(a, b)| (a - b).powi(2)).sum();
        let den: f64 = exact[r].iter().map(|a| a * a).sum();
        (num / den).sqrt()
    };
    let mut late = Vec::new();
    for (order, floor) in [(4, 1e-3), (6, 1e-5), (8, 1e-6)] {
        n.synthesis =
            SynthesisSettings { max_order: order, amplitude_floor: floor, ..n.synthesis.clone().into_inner() }.check("lab.toml").unwrap();
        let s = synthesizer(&n);
        let rendered = s.impulse_response(x).unwrap().samples;
        // Taper the rendered response as the solver does.
        let solver = ExactSolver::new(s.graph(), 16000.0, rendered.len(), 0);
        let nfft = solver.fft_len();
        let mut planner = RealFftPlanner::<f64>::new();
        let mut buf = rendered.clone();
        buf.resize(nfft, 0.0);
        let mut spec = planner.plan_fft_forward(nfft).make_output_vec();
        planner.plan_fft_forward(nfft).process(&mut buf, &mut spec).unwrap();
        for (v, w) in spec.iter_mut().zip(solver.taper()) {
            *v *= w / nfft as f64;
        }
        planner.plan_fft_inverse(nfft).process(&mut spec, &mut buf).unwrap();
        if order >= 6 {
            let early = window_error(&buf, 0..1600);
            assert!(early < 0.02, "order {order}: first 0.1 s differ by {early}");
        }
        late.push(window_error(&buf, 3200..4000));
    }
    assert!(late[1] < 0.7 * late[0] && late[2] < 0.7 * late[1], "late-window errors by order {late:?}");
}

/// An off-axis sensor hears the (1,1) mode's echo at the group delay 2L/c_g(f), and nothing
/// of it on the axis.
#[test]
fn off_axis_mode_echo_travels_at_the_group_velocity() {
    let text = format!(
        r#"
        [medium]
        speed_of_sound_mps = 343.0
        [synthesis]
        sample_rate_hz = 16000
        duration_s = 0.25
        sensor_radius_ratio = 0.8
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
        length_m = 30.0
        "#
    );
    let n = net(&text);
    let s = synthesizer(&n);
    let l = 10.0;
    let solver = ExactSolver::new(s.graph(), 16000.0, 4000, 0);
    let site = s.site(l).unwrap();
    let mode = solver.mode_11_response(site, 0.8).unwrap();
    assert!(solver.mode_11_response(site, 0.0).unwrap().iter().all(|&v| v == 0.0));
    let fc = cut_on_hz(0.15, 343.0);
    let nfft = 8192;
    let mut planner = RealFftPlanner::<f64>::new();
    let mut buf = mode.clone();
    buf.resize(nfft, 0.0);
    let fwd = planner.plan_fft_forward(nfft);
    let mut spec = fwd.make_output_vec();
    fwd.process(&mut buf, &mut spec).unwrap();
    for f0 in [1.2 * fc, 1.6 * fc] {
        // Narrow Gaussian band around f0, analytic signal by a one-sided inverse FFT.
        let bw = 30.0;
        let mut analytic: Vec<Complex64> = vec![Complex64::new(0.0, 0.0); nfft];
        for (k, v) in spec.iter().enumerate() {
            let f = k as f64 * 16000.0 / nfft as f64;
            analytic[k] = v * (-((f - f0) / bw).powi(2)).exp();
        }
        rustfft::FftPlanner::new().plan_fft_inverse(nfft).process(&mut analytic);
        let peak = (0..mode.len()).max_by(|&a, &b| analytic[a].norm().total_cmp(&analytic[b].norm())).unwrap();
        let expected = 2.0 * l / group_velocity_mps(f0, fc, 343.0);
        let got = peak as f64 / 16000.0;
        assert!((got - expected).abs() < 0.004, "f0 = {f0:.0} Hz: echo at {got:.4} s, group delay {expected:.4} s");
        assert!(got > 2.0 * l / 343.0 + 0.01, "the mode is slower than the plane wave");
    }
}

/// No lost samples: with the robot 5 cm from a closed end (its echo 4.7 samples after the
/// emission at 16 kHz), the DFT of the exact method's `ir.wav` form (`folded`, direct sound
/// included) equals 1 + H(f) from the real-frequency solve to 10⁻⁵ of the direct sound on every
/// bin below the taper. The causal samples alone, the pre-ringing dropped, miss by far more.
#[test]
fn the_response_keeps_its_pre_ringing_so_its_spectrum_is_the_transfer_function() {
    let n = net(&closed_to_anechoic("[synthesis]\nmethod = \"exact\"\nduration_s = 0.1", 2.0));
    let s = Synthesizer::new(&n.network, n.network.default_route().unwrap(), n.synthesis.clone());
    let ir = s.impulse_response(0.05).unwrap();
    let fs = 16000.0;
    let spectrum = |h: &[f64]| {
        let mut buf = h.to_vec();
        let mut planner = RealFftPlanner::<f64>::new();
        let fft = planner.plan_fft_forward(buf.len());
        let mut spec = fft.make_output_vec();
        fft.process(&mut buf, &mut spec).unwrap();
        spec
    };
    let folded = spectrum(&ir.folded(1.0));
    let mut causal = ir.causal().to_vec();
    causal[0] += 1.0;
    let causal = spectrum(&causal);
    let len = ir.causal().len();
    let bins: Vec<usize> = (1..len / 2).filter(|&k| (k as f64 * fs / len as f64) < 0.75 * fs / 2.0).collect();
    let freqs: Vec<f64> = bins.iter().map(|&k| k as f64 * fs / len as f64).collect();
    let h = s.transfer_function(0.05, &freqs).unwrap();
    let worst = |spec: &[Complex64]| bins.iter().zip(&h).map(|(&k, h)| (spec[k] - (1.0 + h)).norm()).fold(0.0, f64::max);
    assert!(h.iter().any(|h| h.norm() > 0.9), "the closed end's echo is there");
    assert!(worst(&folded) < 1e-5, "folded: {:.2e}", worst(&folded));
    assert!(worst(&causal) > 1e-3, "causal only: {:.2e}", worst(&causal));
}

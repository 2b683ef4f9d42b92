//! `echopipe study`: detection precision and recall on a layout (default the lab network).
//!
//! * `sensing`: against sensing duration and SNR, the trends of the paper's Fig. 4(b) and
//!   4(f). Duration study: the background noise has a fixed power (set so that a 1 s chirp in
//!   a 1.5 s recording has `--snr-db`, default 0 dB); a shorter chirp carries less energy, so
//!   its recording's SNR falls as 10·log10 of its share of signal power. SNR study: a 1 s chirp
//!   at SNRs from clean (60 dB) down to −26 dB.
//! * `sensor-position`: against the sensor's radial position r/a, the trend of Fig. 4(d). Off
//!   the axis the sensor excites the (1,1) mode above its cut-on (1340 Hz in the lab's 150 mm
//!   pipe; `sim::acoustics::sensor_mode`). Each position is scored twice: with the front end's
//!   band reaching the chirp's top frequency (higher-frequency echoes included, the paper's
//!   light bars) and with the default band, whose upper edge lies below cut-on (the low-pass
//!   filter, the dark bars). The survey SNR is the layout's.
//!
//! Every setting scores all recordings of one survey.

use localize::files::write_bytes_atomic;
use localize::scoring::{BLANK_MARGIN_M, Score, ScoreSettings, score};
use localize::sensing::{FrontEnd, FrontEndSettings, RANGE_MARGIN_M};
use plotters::prelude::*;
use sim::acoustics::settings::SynthesisSettings;
use sim::robot::dataset::PoseRun;
use sim::robot::settings::SurveySettings;
use std::path::PathBuf;

/// The studies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    /// Precision and recall against sensing duration and SNR (Fig. 4(b), 4(f)).
    Sensing,
    /// Precision and recall against the sensor's radial position, with and without the
    /// low-pass filter (Fig. 4(d)).
    SensorPosition,
}

/// Arguments of `echopipe study`.
#[derive(clap::Args)]
pub struct Args {
    /// Which study.
    #[arg(value_enum)]
    pub which: Which,
    /// Output folder for <study>.csv and <study>.svg.
    #[arg(long, default_value = "out/study")]
    pub out: PathBuf,
    /// Layout.
    #[arg(long, default_value = "networks/lab.toml")]
    pub network: PathBuf,
    /// SNR of the 1 s reference chirp in the duration study, dB.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub snr_db: f64,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// The front end's view of one recording: its envelope over ξ and its detections.
struct Trace {
    /// Envelope samples, one per sample of the impulse response.
    envelope: Vec<f64>,
    /// ξ of envelope sample n is n·`metres_per_sample`.
    metres_per_sample: f64,
    /// Detected echo distances, m.
    detections: Vec<f64>,
}

/// Scores the detections of one simulated survey with synthesis settings `synthesis` and
/// front-end settings `fe_settings`; also returns the middle recording's trace.
fn score_setting(
    net: &sim::network::Network,
    s: &SurveySettings,
    synthesis: &SynthesisSettings,
    fe_settings: &FrontEndSettings,
) -> anyhow::Result<(Score, Trace)> {
    let route = net.default_route()?;
    let route_length_m = route.length_m;
    let run = PoseRun::new(net, route, synthesis.clone(), s)?;
    let n = (s.recording_s * s.sample_rate_hz as f64).round() as usize;
    let fe = FrontEnd::new(fe_settings.clone(), &run.chirp, n, s.sample_rate_hz as f64, net.medium.speed_of_sound_mps, route_length_m)?;
    let middle = run.trajectory.positions_m.len() / 2;
    // Per pose: detections, true arrivals, and the envelope of the middle pose.
    let per_pose = run.map(|i, ir, rec| {
        let processed = fe.process("r", &rec.samples);
        Ok((processed.echoes.distances_m, ir.arrivals, (i == middle).then_some(processed.envelope)))
    })?;
    let mut total = Score::default();
    let mut trace = Trace {
        envelope: Vec::new(),
        metres_per_sample: net.medium.speed_of_sound_mps / (2.0 * s.sample_rate_hz as f64),
        detections: Vec::new(),
    };
    for (det, arr, env) in per_pose {
        total.add(score(
            &det,
            &arr,
            &[],
            ScoreSettings::default(),
            fe_settings.blank_m + BLANK_MARGIN_M,
            route_length_m + RANGE_MARGIN_M,
            0.0,
        ));
        if let Some(e) = env {
            trace.envelope = e;
            trace.detections = det;
        }
    }
    Ok((total, trace))
}

/// Runs the study.
pub fn run(a: Args) -> anyhow::Result<()> {
    anyhow::ensure!(a.snr_db.is_finite(), "--snr-db must be a number of dB");
    let sc = super::load_scenario(&a.network)?;
    localize::dataset::folder::check_output_folder(&a.out, false)?;
    super::ensure_dir(&a.out)?;
    let base = SurveySettings { seed: a.seed, ..sc.survey.clone() };
    match a.which {
        Which::Sensing => sensing(&a, &sc, &base),
        Which::SensorPosition => sensor_position(&a, &sc, &base),
    }
}

/// Radial positions r/a of the sensor-position study.
const RADIAL_POSITIONS: [f64; 7] = [0.0, 0.15, 0.35, 0.5, 0.65, 0.8, 0.95];

fn sensor_position(a: &Args, sc: &sim::scenario::Scenario, base: &SurveySettings) -> anyhow::Result<()> {
    let low_pass = FrontEndSettings { band_order: 8, ..FrontEndSettings::default() };
    let wide =
        FrontEndSettings { band_hz: (low_pass.band_hz.0, base.chirp.end_hz.min(0.45 * base.sample_rate_hz as f64)), ..low_pass.clone() };
    let pb = crate::progress::bar(RADIAL_POSITIONS.len() as u64 * 2, "study");
    let mut rows: Vec<(f64, Score, Score)> = Vec::new();
    let mut traces: Vec<(f64, Trace, Trace)> = Vec::new();
    for &rho in &RADIAL_POSITIONS {
        let synthesis = SynthesisSettings { sensor_radius_ratio: rho, ..sc.synthesis.clone() };
        let (with_high, wide_trace) = score_setting(&sc.network, base, &synthesis, &wide)?;
        pb.inc(1);
        let (filtered, low_trace) = score_setting(&sc.network, base, &synthesis, &low_pass)?;
        pb.inc(1);
        rows.push((rho, with_high, filtered));
        traces.push((rho, wide_trace, low_trace));
    }
    pb.finish_and_clear();
    let (lo, hi) = (low_pass.band_hz.1, wide.band_hz.1);
    let mut csv = String::from("radius_ratio,band_top_hz,precision,recall\n");
    crate::say!("| r/a | precision, band to {hi:.0} Hz | recall | precision, low-passed to {lo:.0} Hz | recall |\n|---|---|---|---|---|");
    for (rho, w, f) in &rows {
        csv.push_str(&format!("{rho},{hi},{:.4},{:.4}\n{rho},{lo},{:.4},{:.4}\n", w.precision(), w.recall(), f.precision(), f.recall()));
        crate::say!("| {rho:.2} | {:.3} | {:.3} | {:.3} | {:.3} |", w.precision(), w.recall(), f.precision(), f.recall());
    }
    write_bytes_atomic(&a.out.join("sensor_position.csv"), csv.as_bytes())?;
    for ext in ["svg", "png"] {
        let path = a.out.join(format!("sensor_position.{ext}"));
        crate::draw_to!(&path, (800, 450), |root| {
            root.fill(&WHITE).map_err(crate::plot::pe)?;
            let mut chart = ChartBuilder::on(root)
                .caption("Sensor position in the cross-section", ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(45)
                .build_cartesian_2d(0.0f64..1.0, 0.0..1.05)
                .map_err(crate::plot::pe)?;
            chart.configure_mesh().x_desc("radial position r/a").y_desc("precision / recall").draw().map_err(crate::plot::pe)?;
            // (label, colour, low-passed?, precision?)
            let series = [
                (format!("precision, band to {hi:.0} Hz"), 1, false, true),
                (format!("recall, band to {hi:.0} Hz"), 0, false, false),
                (format!("precision, low-passed to {lo:.0} Hz"), 1, true, true),
                (format!("recall, low-passed to {lo:.0} Hz"), 0, true, false),
            ];
            for (label, colour, solid, precision) in series {
                let value = |r: &(f64, Score, Score)| {
                    let sc = if solid { &r.2 } else { &r.1 };
                    if precision { sc.precision() } else { sc.recall() }
                };
                let style =
                    if solid { crate::plot::colour(colour).stroke_width(3) } else { crate::plot::colour(colour).mix(0.45).stroke_width(2) };
                chart
                    .draw_series(LineSeries::new(rows.iter().map(|r| (r.0, value(r))), style))
                    .map_err(crate::plot::pe)?
                    .label(label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerLeft)
                .background_style(WHITE)
                .border_style(BLACK)
                .draw()
                .map_err(crate::plot::pe)?;
        })?;
    }
    draw_traces(&traces, (hi, lo), &a.out.join("sensor_position_envelopes.png"))?;
    crate::say!("wrote {}/sensor_position.csv, .svg, .png and sensor_position_envelopes.png", a.out.display());
    Ok(())
}

/// The middle recording's envelope at each radial position, one row per position, with its
/// detections as dots: the paper's Fig. 4(c), for the wide band (left) and the low-passed one.
fn draw_traces(traces: &[(f64, Trace, Trace)], tops: (f64, f64), path: &std::path::Path) -> anyhow::Result<()> {
    let max_xi = traces.iter().flat_map(|t| [&t.1, &t.2]).map(|t| t.envelope.len() as f64 * t.metres_per_sample).fold(1.0, f64::max);
    crate::draw_to!(path, (1200, 520), |root| {
        root.fill(&WHITE).map_err(crate::plot::pe)?;
        let (left, right) = root.split_horizontally(600);
        for (panel, area, top) in [(0, &left, tops.0), (1, &right, tops.1)] {
            let caption = if panel == 0 { format!("band to {top:.0} Hz") } else { format!("low-passed to {top:.0} Hz") };
            let mut chart = ChartBuilder::on(area)
                .caption(caption, ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(45)
                .build_cartesian_2d(0.0..max_xi, -0.1..traces.len() as f64)
                .map_err(crate::plot::pe)?;
            let row_label = |v: &f64| {
                let k = v.round();
                if (v - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < traces.len() {
                    format!("{:.2}", traces[k as usize].0)
                } else {
                    String::new()
                }
            };
            chart
                .configure_mesh()
                .x_desc("echo distance ξ (m)")
                .y_desc("sensor position r/a (one envelope per row)")
                .y_labels(traces.len() + 1)
                .y_label_formatter(&row_label)
                .draw()
                .map_err(crate::plot::pe)?;
            for (row, (_, wide, low)) in traces.iter().enumerate() {
                let t = if panel == 0 { wide } else { low };
                let peak = t.envelope.iter().fold(1e-12_f64, |m, &v| m.max(v));
                let y = |v: f64| row as f64 + 0.9 * v / peak;
                chart
                    .draw_series(LineSeries::new(
                        t.envelope.iter().enumerate().map(|(n, &v)| (n as f64 * t.metres_per_sample, y(v))),
                        crate::plot::colour(row % 8).stroke_width(1),
                    ))
                    .map_err(crate::plot::pe)?;
                let at = |d: f64| t.envelope.get((d / t.metres_per_sample).round() as usize).copied().unwrap_or(0.0);
                chart.draw_series(t.detections.iter().map(|&d| Circle::new((d, y(at(d))), 3, BLACK.filled()))).map_err(crate::plot::pe)?;
            }
        }
    })?;
    Ok(())
}

fn sensing(a: &Args, sc: &sim::scenario::Scenario, base: &SurveySettings) -> anyhow::Result<()> {
    let fe = FrontEndSettings::default();
    let echo_s: f64 = 0.5;
    let durations: [f64; 10] = [0.01, 0.03, 0.1, 0.3, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0];
    let snrs = [60.0, 20.0, 10.0, 0.0, -6.0, -12.0, -18.0, -26.0];
    let pb = crate::progress::bar((durations.len() + snrs.len()) as u64, "study");
    let mut rows: Vec<(&str, f64, f64, Score)> = Vec::new();
    for &d in &durations {
        let share = (d / (d + echo_s)) / (1.0 / (1.0 + echo_s));
        let snr = a.snr_db + 10.0 * share.log10();
        let s = SurveySettings {
            recording_s: d + echo_s,
            snr_db: snr,
            chirp: sim::robot::settings::ChirpSettings { duration_s: d, fade_s: (0.01f64).min(d / 4.0), ..base.chirp.clone() },
            ..base.clone()
        };
        rows.push(("duration_s", d, snr, score_setting(&sc.network, &s, &sc.synthesis, &fe)?.0));
        pb.inc(1);
    }
    for &snr in &snrs {
        let s = SurveySettings { snr_db: snr, ..base.clone() };
        rows.push(("snr_db", snr, snr, score_setting(&sc.network, &s, &sc.synthesis, &fe)?.0));
        pb.inc(1);
    }
    pb.finish_and_clear();
    let mut csv = String::from("study,value,snr_db,precision,recall\n");
    crate::say!("| study | value | SNR (dB) | precision | recall |\n|---|---|---|---|---|");
    for (k, v, snr, sc) in &rows {
        csv.push_str(&format!("{k},{v},{snr:.2},{:.4},{:.4}\n", sc.precision(), sc.recall()));
        crate::say!("| {k} | {v} | {snr:.1} | {:.3} | {:.3} |", sc.precision(), sc.recall());
    }
    write_bytes_atomic(&a.out.join("sensing.csv"), csv.as_bytes())?;
    let path = a.out.join("sensing.svg");
    let panel = |k: &str| rows.iter().filter(|r| r.0 == k).map(|r| (r.1, r.3.precision(), r.3.recall())).collect::<Vec<_>>();
    let (dur, snr) = (panel("duration_s"), panel("snr_db"));
    crate::draw_to!(&path, (1100, 450), |root| {
        root.fill(&WHITE).map_err(crate::plot::pe)?;
        let (left, right) = root.split_horizontally(550);
        let mut c1 = ChartBuilder::on(&left)
            .caption("Sensing duration", ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d((0.01f64..20.0).log_scale(), 0.0..1.05)
            .map_err(crate::plot::pe)?;
        c1.configure_mesh().x_desc("chirp duration (s)").y_desc("precision / recall").draw().map_err(crate::plot::pe)?;
        c1.draw_series(LineSeries::new(dur.iter().map(|p| (p.0, p.1)), crate::plot::colour(1).stroke_width(2)))
            .map_err(crate::plot::pe)?
            .label("precision")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], crate::plot::colour(1)));
        c1.draw_series(LineSeries::new(dur.iter().map(|p| (p.0, p.2)), crate::plot::colour(0).stroke_width(2)))
            .map_err(crate::plot::pe)?
            .label("recall")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], crate::plot::colour(0)));
        c1.configure_series_labels().background_style(WHITE).border_style(BLACK).draw().map_err(crate::plot::pe)?;
        let mut c2 = ChartBuilder::on(&right)
            .caption("Background noise", ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(-28.0f64..62.0, 0.0..1.05)
            .map_err(crate::plot::pe)?;
        c2.configure_mesh().x_desc("SNR (dB)").y_desc("precision / recall").draw().map_err(crate::plot::pe)?;
        c2.draw_series(LineSeries::new(snr.iter().map(|p| (p.0, p.1)), crate::plot::colour(1).stroke_width(2))).map_err(crate::plot::pe)?;
        c2.draw_series(LineSeries::new(snr.iter().map(|p| (p.0, p.2)), crate::plot::colour(0).stroke_width(2))).map_err(crate::plot::pe)?;
    })?;
    crate::say!("wrote {}/sensing.csv and sensing.svg", a.out.display());
    Ok(())
}

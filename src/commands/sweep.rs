//! `echopipe sweep`: the paper's Figures 7 and 8 and the journal's Table II on the
//! measurement-level simulator.

use crate::evaluation::{FIGURES, Row, Setting, figure_settings, run_trial};
use localize::files::write_bytes_atomic;
use localize::measurement_model::PipeMap;
use localize::slam::Algorithm;
use localize::slam::metrics::median;
use plotters::prelude::*;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Arguments of `echopipe sweep`.
#[derive(clap::Args)]
pub struct Args {
    /// Figure: 7a, 7b, 7c, 7d, 8a, 8b, 8c, 8d or table2.
    #[arg(long)]
    pub figure: String,
    /// Trials per setting (default 25; 50 for table2).
    #[arg(long)]
    pub trials: Option<u64>,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Layout whose default route and map are simulated.
    #[arg(long, default_value = "networks/long_pipe.toml")]
    pub network: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "out/sweep")]
    pub out: PathBuf,
}

/// Runs every trial of every setting in parallel; rows come back in (setting, trial,
/// algorithm) order whatever the thread count.
pub fn run_sweep(
    settings: &[Setting],
    map: &PipeMap,
    route_length_m: f64,
    seed: u64,
    trials: u64,
    progress: &(dyn Fn() + Sync),
) -> Vec<Row> {
    let jobs: Vec<(usize, u64)> = (0..settings.len()).flat_map(|s| (0..trials).map(move |t| (s, t))).collect();
    jobs.par_iter()
        .flat_map_iter(|&(s, t)| {
            let rows = run_trial(s, &settings[s], map, route_length_m, seed, t);
            progress();
            rows
        })
        .collect()
}

/// The CSV text.
pub fn csv(settings: &[Setting], rows: &[Row]) -> String {
    let mut out = String::from("figure,case,algorithm,parameter,value,trial,error_rate,median_error_m,mean_error_m\n");
    for r in rows {
        let s = &settings[r.setting];
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{:.6},{:.6},{:.6}",
            s.figure,
            s.case,
            r.algorithm.name(),
            s.parameter,
            s.value,
            r.trial,
            r.metrics.error_rate,
            r.metrics.median_error_m,
            r.metrics.mean_error_m
        );
    }
    out
}

fn algorithms_of(settings: &[Setting]) -> Vec<Algorithm> {
    Algorithm::ALL.into_iter().filter(|a| settings.iter().any(|s| s.algorithms.contains(a))).collect()
}

/// Medians per setting and algorithm, as Markdown.
pub fn summary(settings: &[Setting], rows: &[Row], trials: u64) -> String {
    let algs = algorithms_of(settings);
    let mut out = format!(
        "# Sweep {} ({} trials per setting)\n\nMedian error rate / median of the per-trajectory median error (m).\n\n| {} |",
        settings[0].figure, trials, settings[0].parameter
    );
    for a in &algs {
        let _ = write!(out, " {} |", a.name());
    }
    out.push_str("\n|---|");
    out.push_str(&"---|".repeat(algs.len()));
    out.push('\n');
    for (i, s) in settings.iter().enumerate() {
        let _ = write!(out, "| {} |", s.value);
        for a in &algs {
            let sel: Vec<&Row> = rows.iter().filter(|r| r.setting == i && r.algorithm == *a).collect();
            if sel.is_empty() {
                out.push_str(" — |");
            } else {
                let er: Vec<f64> = sel.iter().map(|r| r.metrics.error_rate).collect();
                let me: Vec<f64> = sel.iter().map(|r| r.metrics.median_error_m).collect();
                let _ = write!(out, " {:.3} / {:.3} |", median(&er), median(&me));
            }
        }
        out.push('\n');
    }
    out
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let pos = q * (v.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    v[lo] + (v[hi] - v[lo]) * (pos - lo as f64)
}

/// Box plots of the error rate per setting, a colour per algorithm (as in the paper).
pub fn draw_boxes(settings: &[Setting], rows: &[Row], path: &Path) -> anyhow::Result<()> {
    let algs = algorithms_of(settings);
    let k = algs.len() as f64;
    let width = 0.8 / k;
    let labels: Vec<String> = settings.iter().map(|s| format!("{}", s.value)).collect();
    crate::draw_to!(path, (1000, 500), |root| {
        root.fill(&WHITE).map_err(crate::plot::pe)?;
        let mut chart = ChartBuilder::on(root)
            .caption(format!("Figure {}: error rate against {}", settings[0].figure, settings[0].parameter), ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(-0.5..(settings.len() as f64 - 0.5), 0.0..1.02)
            .map_err(crate::plot::pe)?;
        chart
            .configure_mesh()
            .x_labels(settings.len())
            .x_label_formatter(&|v| labels.get(v.round() as usize).filter(|_| (v - v.round()).abs() < 1e-6).cloned().unwrap_or_default())
            .x_desc(settings[0].parameter)
            .y_desc("error rate (share of poses off by > 0.5 m)")
            .disable_x_mesh()
            .draw()
            .map_err(crate::plot::pe)?;
        for (ai, a) in algs.iter().enumerate() {
            let col = crate::plot::colour(ai);
            for si in 0..settings.len() {
                let mut v: Vec<f64> = rows.iter().filter(|r| r.setting == si && r.algorithm == *a).map(|r| r.metrics.error_rate).collect();
                if v.is_empty() {
                    continue;
                }
                let (q0, q1, q2, q3, q4) =
                    (quantile(&mut v, 0.0), quantile(&mut v, 0.25), quantile(&mut v, 0.5), quantile(&mut v, 0.75), quantile(&mut v, 1.0));
                let c = si as f64 + (ai as f64 - (k - 1.0) / 2.0) * width;
                let (l, r) = (c - 0.4 * width, c + 0.4 * width);
                chart
                    .draw_series(std::iter::once(Rectangle::new([(l, q1), (r, q3.max(q1 + 0.004))], col.mix(0.35).filled())))
                    .map_err(crate::plot::pe)?;
                chart
                    .draw_series(std::iter::once(PathElement::new(vec![(l, q2), (r, q2)], col.stroke_width(2))))
                    .map_err(crate::plot::pe)?;
                chart.draw_series(std::iter::once(PathElement::new(vec![(c, q0), (c, q1)], col))).map_err(crate::plot::pe)?;
                chart.draw_series(std::iter::once(PathElement::new(vec![(c, q3), (c, q4)], col))).map_err(crate::plot::pe)?;
            }
            chart
                .draw_series(std::iter::once(PathElement::new(vec![(-1.0, -1.0), (-1.0, -1.0)], col)))
                .map_err(crate::plot::pe)?
                .label(a.name())
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], col.filled()));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE)
            .border_style(BLACK)
            .draw()
            .map_err(crate::plot::pe)?;
    })
}

/// Runs the command.
pub fn run(a: Args) -> anyhow::Result<()> {
    let settings = figure_settings(&a.figure)
        .ok_or_else(|| anyhow::anyhow!("unknown figure `{}`; the figures are: {}", a.figure, FIGURES.join(", ")))?;
    let trials = a.trials.unwrap_or(if a.figure == "table2" { 50 } else { 25 });
    anyhow::ensure!(trials >= 1, "--trials must be at least 1");
    let net = super::load_network(&a.network)?;
    let route = net.default_route()?;
    let m = route.map(&net);
    let map = PipeMap::new(m.positions_m(), m.lateral_lengths_m());
    super::ensure_dir(&a.out)?;
    let started = std::time::Instant::now();
    let pb = crate::progress::bar(settings.len() as u64 * trials, "trials");
    let rows = run_sweep(&settings, &map, route.length_m, a.seed, trials, &|| pb.inc(1));
    pb.finish_and_clear();
    write_bytes_atomic(&a.out.join("sweep.csv"), csv(&settings, &rows).as_bytes())?;
    let text = summary(&settings, &rows, trials);
    write_bytes_atomic(&a.out.join("summary.md"), text.as_bytes())?;
    for ext in ["svg", "png"] {
        draw_boxes(&settings, &rows, &a.out.join(format!("sweep.{ext}")))?;
    }
    println!("{text}");
    println!(
        "{} trials in {:.1} s; wrote {}/sweep.csv, summary.md, sweep.svg/.png",
        settings.len() as u64 * trials,
        started.elapsed().as_secs_f64(),
        a.out.display()
    );
    Ok(())
}

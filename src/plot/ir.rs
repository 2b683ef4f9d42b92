//! Impulse-response pictures: one response with its arrivals, and the stack of envelopes along
//! a survey with detected echoes marked (the paper's Fig. 5(e)).

use localize::dataset::truth::Arrival;
use plotters::prelude::*;
use std::path::Path;

/// One impulse response against echo distance ξ = c·t/2, with arrivals above 1 % marked.
pub fn draw_single(samples: &[f64], sample_rate_hz: u32, c: f64, arrivals: &[Arrival], path: &Path) -> anyhow::Result<()> {
    let xi = |n: usize| c * n as f64 / sample_rate_hz as f64 / 2.0;
    let spikes = arrivals.iter().filter(|a| a.amplitude.abs() > 0.01).map(|a| a.amplitude.abs());
    let peak = samples.iter().map(|v| v.abs()).chain(spikes).fold(1e-12_f64, f64::max);
    crate::draw_to!(path, (1000, 450), |root| {
        root.fill(&WHITE).map_err(super::pe)?;
        let mut chart = ChartBuilder::on(root)
            .caption("Impulse response", ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..xi(samples.len()), (-1.1 * peak)..(1.1 * peak))
            .map_err(super::pe)?;
        chart.configure_mesh().x_desc("echo distance ξ (m)").y_desc("h").draw().map_err(super::pe)?;
        chart
            .draw_series(LineSeries::new(samples.iter().enumerate().map(|(n, &v)| (xi(n), v)), super::colour(0)))
            .map_err(super::pe)?
            .label("impulse response")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], super::colour(0)));
        // Labelled arrivals above 1 %, one colour per order (1, 2, 3 and more).
        for (order, name) in [(1, "first-order arrival"), (2, "second-order arrival"), (3, "third order and higher")] {
            let col = super::colour(order + 1);
            let spikes = arrivals
                .iter()
                .filter(|a| a.amplitude.abs() > 0.01 && (a.order as usize).min(3) == order)
                .map(|a| PathElement::new(vec![(a.distance_m, 0.0), (a.distance_m, a.amplitude)], col.stroke_width(2)));
            chart
                .draw_series(spikes)
                .map_err(super::pe)?
                .label(name)
                .legend(move |(x, y)| PathElement::new(vec![(x + 10, y - 6), (x + 10, y + 6)], col.stroke_width(2)));
        }
        super::legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    })
}

/// One row of the stack: the envelope of a recording, the position it was taken at, and
/// the distances of its detected echoes.
pub struct StackRow<'a> {
    /// Robot position (true or estimated) in m, used as the vertical offset.
    pub position_m: f64,
    /// Envelope samples (any scale; each row is normalised).
    pub envelope: &'a [f64],
    /// Detected echo distances in m.
    pub detections: &'a [f64],
}

/// Most rows the stack draws; a longer survey is drawn every k-th recording.
const MAX_STACK_ROWS: usize = 60;

/// The stack of envelopes, each offset to its recording's position, with detections as dots.
/// Readable on long surveys: at most [`MAX_STACK_ROWS`] rows (every k-th recording), each
/// scaled to 0.9 of the gap to the next row up (so close poses do not overlap), and ξ clipped
/// to `max_distance_m` (the sensing range).
pub fn draw_stack(rows: &[StackRow<'_>], sample_rate_hz: u32, c: f64, max_distance_m: f64, path: &Path) -> anyhow::Result<()> {
    let xi = |n: usize| c * n as f64 / sample_rate_hz as f64 / 2.0;
    let every = rows.len().div_ceil(MAX_STACK_ROWS).max(1);
    let mut shown: Vec<&StackRow> = rows.iter().step_by(every).collect();
    shown.sort_by(|a, b| a.position_m.total_cmp(&b.position_m));
    let (lo, hi) = shown.iter().fold((f64::MAX, f64::MIN), |(l, h), r| (l.min(r.position_m), h.max(r.position_m)));
    let mean_gap = if shown.len() > 1 { (hi - lo) / (shown.len() - 1) as f64 } else { 1.0 };
    let mean_gap = if mean_gap > 0.0 { mean_gap } else { 1.0 };
    let caption = if every > 1 {
        format!("Impulse-response envelopes along the survey (every {every}th of {} recordings)", rows.len())
    } else {
        "Impulse-response envelopes along the survey".to_string()
    };
    crate::draw_to!(path, (1000, 800), |root| {
        root.fill(&WHITE).map_err(super::pe)?;
        let mut chart = ChartBuilder::on(root)
            .caption(caption.as_str(), ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..max_distance_m, (lo - mean_gap)..(hi + 2.0 * mean_gap))
            .map_err(super::pe)?;
        chart.configure_mesh().x_desc("echo distance ξ (m)").y_desc("robot position (m)").draw().map_err(super::pe)?;
        for (k, r) in shown.iter().enumerate() {
            let gap = shown.get(k + 1).map(|n| n.position_m - r.position_m).filter(|g| *g > 1e-9).unwrap_or(mean_gap);
            let peak = r.envelope.iter().fold(1e-30_f64, |m, v| m.max(v.abs()));
            let scale = 0.9 * gap / peak;
            let pts = r
                .envelope
                .iter()
                .enumerate()
                .take_while(|(n, _)| xi(*n) <= max_distance_m)
                .map(|(n, &v)| (xi(n), r.position_m + v * scale));
            let line = chart.draw_series(LineSeries::new(pts, super::colour(0))).map_err(super::pe)?;
            if k == 0 {
                line.label("envelope (each row scaled to its gap)")
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], super::colour(0)));
            }
            let dots = chart
                .draw_series(
                    r.detections
                        .iter()
                        .filter(|&&d| d <= max_distance_m)
                        .map(|&d| Circle::new((d, r.position_m), 2, super::colour(1).filled())),
                )
                .map_err(super::pe)?;
            if k == 0 {
                dots.label("detected echo").legend(|(x, y)| Circle::new((x + 10, y), 3, super::colour(1).filled()));
            }
        }
        super::legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    })
}

//! Impulse-response pictures: one response with its arrivals, and the stack of envelopes along
//! a survey with detected echoes marked (the paper's Fig. 5(e)).

use localize::dataset::truth::Arrival;
use plotters::prelude::*;
use std::path::Path;

/// One impulse response against echo distance ξ = c·t/2, with arrivals above 1 % marked.
pub fn draw_single(samples: &[f64], sample_rate_hz: u32, c: f64, arrivals: &[Arrival], path: &Path) -> anyhow::Result<()> {
    let xi = |n: usize| c * n as f64 / sample_rate_hz as f64 / 2.0;
    let peak = samples.iter().fold(1e-12_f64, |m, v| m.max(v.abs()));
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
        chart.draw_series(LineSeries::new(samples.iter().enumerate().map(|(n, &v)| (xi(n), v)), super::colour(0))).map_err(super::pe)?;
        for a in arrivals.iter().filter(|a| a.amplitude.abs() > 0.01) {
            let col = super::colour(1 + a.order.min(3) as usize);
            chart
                .draw_series(std::iter::once(PathElement::new(vec![(a.distance_m, 0.0), (a.distance_m, a.amplitude)], col.stroke_width(2))))
                .map_err(super::pe)?;
        }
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

/// The stack of envelopes, each offset to its recording's position, with detections as dots.
pub fn draw_stack(rows: &[StackRow<'_>], sample_rate_hz: u32, c: f64, max_distance_m: f64, path: &Path) -> anyhow::Result<()> {
    let xi = |n: usize| c * n as f64 / sample_rate_hz as f64 / 2.0;
    let (lo, hi) = rows.iter().fold((f64::MAX, f64::MIN), |(l, h), r| (l.min(r.position_m), h.max(r.position_m)));
    let spacing = if rows.len() > 1 { (hi - lo) / (rows.len() - 1) as f64 } else { 1.0 };
    crate::draw_to!(path, (1000, 800), |root| {
        root.fill(&WHITE).map_err(super::pe)?;
        let mut chart = ChartBuilder::on(root)
            .caption("Impulse-response envelopes along the survey", ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..max_distance_m, (lo - spacing)..(hi + 2.0 * spacing))
            .map_err(super::pe)?;
        chart.configure_mesh().x_desc("echo distance ξ (m)").y_desc("robot position (m)").draw().map_err(super::pe)?;
        for r in rows {
            let peak = r.envelope.iter().fold(1e-30_f64, |m, v| m.max(v.abs()));
            let scale = 1.8 * spacing / peak;
            let pts = r
                .envelope
                .iter()
                .enumerate()
                .take_while(|(n, _)| xi(*n) <= max_distance_m)
                .map(|(n, &v)| (xi(n), r.position_m + v * scale));
            chart.draw_series(LineSeries::new(pts, super::colour(0))).map_err(super::pe)?;
            chart
                .draw_series(
                    r.detections
                        .iter()
                        .filter(|&&d| d <= max_distance_m)
                        .map(|&d| Circle::new((d, r.position_m), 3, super::colour(1).filled())),
                )
                .map_err(super::pe)?;
        }
    })
}

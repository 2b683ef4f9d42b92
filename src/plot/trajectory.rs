//! Localization pictures: the estimate against the truth with the pipe sections, and the
//! (x, l) probability map as a heat map (the paper's Fig. 5(g)).

use localize::slam::Estimate;
use localize::slam::map::{MappedFeature, ProbabilityMap};
use plotters::prelude::*;
use std::path::Path;

/// Position against pose index: estimate (with ±2σ), dead reckoning and truth; the estimate's
/// points are coloured by pipe section.
pub fn draw(est: &Estimate, dead_reckoning: &[f64], truth: Option<&[f64]>, path: &Path) -> anyhow::Result<()> {
    let n = est.x.len();
    let all = est.x.iter().chain(dead_reckoning).chain(truth.unwrap_or(&[]));
    let (lo, hi) = all.fold((f64::MAX, f64::MIN), |(l, h), &v| (l.min(v), h.max(v)));
    let pad = 0.05 * (hi - lo).max(1.0);
    crate::draw_to!(path, (1000, 550), |root| {
        root.fill(&WHITE).map_err(super::pe)?;
        let mut chart = ChartBuilder::on(root)
            .caption(format!("Localization: {}", est.algorithm.name()), ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), (lo - pad)..(hi + pad))
            .map_err(super::pe)?;
        chart.configure_mesh().x_desc("pose").y_desc("position along the pipe (m)").draw().map_err(super::pe)?;
        let line = |v: &[f64]| v.iter().enumerate().map(|(t, &x)| (t as f64, x)).collect::<Vec<_>>();
        chart
            .draw_series(LineSeries::new(line(dead_reckoning), super::colour(4).stroke_width(1)))
            .map_err(super::pe)?
            .label("odometry")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], super::colour(4)));
        if let Some(t) = truth {
            chart
                .draw_series(LineSeries::new(line(t), BLACK.stroke_width(2)))
                .map_err(super::pe)?
                .label("truth")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        }
        for (k, r) in est.sections.iter().enumerate() {
            let col = super::colour(k % 2 * 2);
            chart.draw_series(r.clone().map(|t| Circle::new((t as f64, est.x[t]), 4, col.filled()))).map_err(super::pe)?;
        }
        chart
            .draw_series(
                est.x
                    .iter()
                    .zip(&est.sigma)
                    .enumerate()
                    .map(|(t, (&x, &s))| PathElement::new(vec![(t as f64, x - 2.0 * s), (t as f64, x + 2.0 * s)], super::colour(0))),
            )
            .map_err(super::pe)?
            .label("estimate ± 2σ (colour: pipe section)")
            .legend(|(x, y)| Circle::new((x + 10, y), 4, super::colour(0).filled()));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE)
            .border_style(BLACK)
            .draw()
            .map_err(super::pe)?;
    })
}

/// The (x, l) map: the probability map as a heat map when the algorithm makes one, mapped
/// features as circles (with ±2σ bars where estimated), true features as crosses.
pub fn draw_map(
    map: Option<&ProbabilityMap>,
    features: &[MappedFeature],
    truth: Option<&(Vec<f64>, Vec<f64>)>,
    path: &Path,
) -> anyhow::Result<()> {
    let xs = features.iter().map(|f| f.x_m).chain(truth.map(|t| t.0.clone()).unwrap_or_default());
    let (mut x0, mut x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    let mut l1 = features.iter().map(|f| f.l_m).chain(truth.map(|t| t.1.clone()).unwrap_or_default()).fold(1.0, f64::max) * 1.15;
    if let Some(m) = map {
        (x0, x1, l1) = (m.x0_m, m.x0_m + m.nx as f64 * m.cell_m, m.nl as f64 * m.cell_m);
    }
    if !(x0.is_finite() && x1 > x0) {
        (x0, x1) = (0.0, 1.0);
    }
    let pad = 0.02 * (x1 - x0);
    crate::draw_to!(path, (1100, 450), |root| {
        root.fill(&WHITE).map_err(super::pe)?;
        let mut chart = ChartBuilder::on(root)
            .caption("(x, l) feature map", ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d((x0 - pad)..(x1 + pad), 0.0..l1)
            .map_err(super::pe)?;
        chart.configure_mesh().x_desc("x along the pipe (m)").y_desc("l, lateral length (m)").disable_mesh().draw().map_err(super::pe)?;
        if let Some(map) = map {
            let c = map.cell_m;
            chart
                .draw_series(map.cells().filter(|&(_, _, v)| v > 0.06).map(|(ix, il, v)| {
                    let x = map.x0_m + ix as f64 * c;
                    let l = il as f64 * c;
                    Rectangle::new([(x, l), (x + c, l + c)], ViridisRGB::get_color(v).filled())
                }))
                .map_err(super::pe)?;
        }
        if let Some((xs, ls)) = truth {
            chart.draw_series(xs.iter().zip(ls).map(|(&x, &l)| Cross::new((x, l), 6, RED.stroke_width(2)))).map_err(super::pe)?;
        }
        let col = super::colour(0);
        chart
            .draw_series(
                features
                    .iter()
                    .filter_map(|f| f.sigma_x_m.map(|s| PathElement::new(vec![(f.x_m - 2.0 * s, f.l_m), (f.x_m + 2.0 * s, f.l_m)], col))),
            )
            .map_err(super::pe)?;
        chart.draw_series(features.iter().map(|f| Circle::new((f.x_m, f.l_m), 6, col.stroke_width(2)))).map_err(super::pe)?;
    })
}

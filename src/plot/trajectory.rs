//! Localization pictures: the estimate against the truth with the pipe sections, and the
//! (x, l) probability map as a heat map (the paper's Fig. 5(g)).

use localize::slam::Estimate;
use localize::slam::map::{MappedFeature, ProbabilityMap};
use plotters::prelude::*;
use std::path::Path;

/// Position against pose index: the estimate with its reported ±2σ band, dead reckoning and
/// truth; the estimate's points coloured by pipe section (alternating), and the route's ends
/// (0 and `route_length_m`) as dashed lines, so an estimate past the end of the pipe shows.
/// Below it, each pose's probability of lying more than 0.5 m off, whose mean (the error rate
/// the estimate expects) is in the caption: where the estimate doubts itself, without a truth
/// to compare.
pub fn draw(est: &Estimate, dead_reckoning: &[f64], truth: Option<&[f64]>, route_length_m: f64, path: &Path) -> anyhow::Result<()> {
    let n = est.x.len();
    let band = est.x.iter().zip(&est.sigma).flat_map(|(&x, &s)| [x - 2.0 * s, x + 2.0 * s]);
    let all = band.chain(dead_reckoning.iter().copied()).chain(truth.unwrap_or(&[]).iter().copied()).chain([0.0, route_length_m]);
    let (lo, hi) = all.filter(|v| v.is_finite()).fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(v), h.max(v)));
    let pad = 0.05 * (hi - lo).max(1.0);
    let expected = est.expected_error_rate();
    crate::draw_to!(path, (1000, 700), |root| {
        root.fill(&WHITE).map_err(super::pe)?;
        let (top, bottom) = root.split_vertically(550);
        let mut chart = ChartBuilder::on(&top)
            .caption(format!("Localization: {} (expected error rate {expected:.3})", est.algorithm.name()), ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), (lo - pad)..(hi + pad))
            .map_err(super::pe)?;
        chart.configure_mesh().x_desc("pose").y_desc("position along the pipe (m)").draw().map_err(super::pe)?;
        let line = |v: &[f64]| v.iter().enumerate().map(|(t, &x)| (t as f64, x)).collect::<Vec<_>>();
        let band_col = super::colour(0).mix(0.18);
        let upper = est.x.iter().zip(&est.sigma).enumerate().map(|(t, (&x, &s))| (t as f64, x + 2.0 * s));
        let lower = est.x.iter().zip(&est.sigma).enumerate().rev().map(|(t, (&x, &s))| (t as f64, x - 2.0 * s));
        chart
            .draw_series(std::iter::once(Polygon::new(upper.chain(lower).collect::<Vec<_>>(), band_col.filled())))
            .map_err(super::pe)?
            .label("reported ± 2σ")
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], band_col.filled()));
        let ends = ShapeStyle { color: BLACK.mix(0.6), filled: false, stroke_width: 1 };
        for (k, end) in [0.0, route_length_m].into_iter().enumerate() {
            let s = chart.draw_series(DashedLineSeries::new([(-0.5, end), (n as f64 - 0.5, end)], 6, 4, ends)).map_err(super::pe)?;
            if k == 0 {
                s.label("route ends").legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], ends));
            }
        }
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
            let s = chart.draw_series(r.clone().map(|t| Circle::new((t as f64, est.x[t]), 4, col.filled()))).map_err(super::pe)?;
            if k < 2 {
                s.label(if k == 0 { "estimate (colours alternate by pipe section)" } else { "estimate, next section" })
                    .legend(move |(x, y)| Circle::new((x + 10, y), 4, col.filled()));
            }
        }
        super::legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        let mut doubt = ChartBuilder::on(&bottom)
            .margin_left(15)
            .margin_right(15)
            .margin_bottom(10)
            .x_label_area_size(30)
            .y_label_area_size(55)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), 0.0..1.0)
            .map_err(super::pe)?;
        doubt.configure_mesh().x_desc("pose").y_desc("P(off > 0.5 m)").y_labels(3).draw().map_err(super::pe)?;
        let bar = super::colour(1).mix(0.7);
        doubt
            .draw_series(
                est.off_probability
                    .iter()
                    .enumerate()
                    .map(|(t, &p)| Rectangle::new([(t as f64 - 0.4, 0.0), (t as f64 + 0.4, p)], bar.filled())),
            )
            .map_err(super::pe)?;
    })
}

/// The (x, l) map: the probability map as a heat map with its colour bar when the algorithm
/// makes one, mapped features as black rings (with ±2σ bars where estimated), true features as
/// red crosses, and a legend.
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
        let (plot, bar) = if map.is_some() { root.split_horizontally(1000) } else { root.split_horizontally(1100) };
        let mut chart = ChartBuilder::on(&plot)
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
            // The colour bar: probability 0.06 (the lowest drawn) to 1.
            let mut cb = ChartBuilder::on(&bar)
                .margin_top(45)
                .margin_bottom(50)
                .margin_left(5)
                .right_y_label_area_size(45)
                .caption("p", ("sans-serif", 14))
                .build_cartesian_2d(0.0..1.0, 0.06..1.0)
                .map_err(super::pe)?;
            cb.configure_mesh()
                .disable_x_mesh()
                .disable_x_axis()
                .disable_y_mesh()
                .y_labels(5)
                .y_label_style(("sans-serif", 12))
                .y_label_formatter(&|v| format!("{v:.1}"))
                .draw()
                .map_err(super::pe)?;
            let steps = 60;
            cb.draw_series((0..steps).map(|k| {
                let (a, b) = (0.06 + 0.94 * k as f64 / steps as f64, 0.06 + 0.94 * (k + 1) as f64 / steps as f64);
                Rectangle::new([(0.0, a), (1.0, b)], ViridisRGB::get_color(0.5 * (a + b)).filled())
            }))
            .map_err(super::pe)?;
        }
        if let Some((xs, ls)) = truth {
            chart
                .draw_series(xs.iter().zip(ls).map(|(&x, &l)| Cross::new((x, l), 6, RED.stroke_width(2))))
                .map_err(super::pe)?
                .label("true feature")
                .legend(|(x, y)| Cross::new((x + 10, y), 5, RED.stroke_width(2)));
        }
        chart
            .draw_series(features.iter().filter_map(|f| {
                f.sigma_x_m.map(|s| PathElement::new(vec![(f.x_m - 2.0 * s, f.l_m), (f.x_m + 2.0 * s, f.l_m)], BLACK.stroke_width(2)))
            }))
            .map_err(super::pe)?;
        // A white ring under a black one: visible on the dark and the bright end of the map.
        chart.draw_series(features.iter().map(|f| Circle::new((f.x_m, f.l_m), 7, WHITE.stroke_width(4)))).map_err(super::pe)?;
        chart
            .draw_series(features.iter().map(|f| Circle::new((f.x_m, f.l_m), 7, BLACK.stroke_width(2))))
            .map_err(super::pe)?
            .label("mapped feature (± 2σ in x)")
            .legend(|(x, y)| Circle::new((x + 10, y), 6, BLACK.stroke_width(2)));
        super::legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    })
}

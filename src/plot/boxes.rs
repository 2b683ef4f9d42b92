//! Box plots of error rates: groups along x (a swept value, or a layout family), one colour
//! per series (an algorithm), as in the paper's Figures 7 and 8. Several panels stack
//! vertically, one per setting.

use plotters::prelude::*;
use std::path::Path;

/// One panel: a title and, per group, one list of values per series (empty where a series
/// has none).
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// (group label, values per series).
    pub groups: Vec<(String, Vec<Vec<f64>>)>,
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let pos = q * (v.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    v[lo] + (v[hi] - v[lo]) * (pos - lo as f64)
}

/// Draws `panels` with `series` names into `path` (SVG or PNG by extension). Boxes span the
/// quartiles, the thick line is the median and the whiskers reach the extremes.
pub fn draw(panels: &[Panel], series: &[String], x_desc: &str, y_desc: &str, path: &Path) -> anyhow::Result<()> {
    let k = series.len().max(1) as f64;
    let width = 0.8 / k;
    let height = 120 + 380 * panels.len() as u32;
    crate::draw_to!(path, (1000, height), |root| {
        root.fill(&WHITE).map_err(super::pe)?;
        let areas = root.split_evenly((panels.len().max(1), 1));
        for (panel, area) in panels.iter().zip(areas.iter()) {
            let labels: Vec<String> = panel.groups.iter().map(|g| g.0.clone()).collect();
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, ("sans-serif", 20))
                .margin(15)
                .x_label_area_size(40)
                .y_label_area_size(55)
                .build_cartesian_2d(-0.5..(labels.len() as f64 - 0.5), 0.0..1.02)
                .map_err(super::pe)?;
            chart
                .configure_mesh()
                .x_labels(labels.len().max(1))
                .x_label_formatter(&|v| {
                    labels.get(v.round() as usize).filter(|_| (v - v.round()).abs() < 1e-6).cloned().unwrap_or_default()
                })
                .x_desc(x_desc)
                .y_desc(y_desc)
                .disable_x_mesh()
                .draw()
                .map_err(super::pe)?;
            for (si, name) in series.iter().enumerate() {
                let col = super::colour(si);
                for (gi, (_, per_series)) in panel.groups.iter().enumerate() {
                    let mut v = per_series.get(si).cloned().unwrap_or_default();
                    if v.is_empty() {
                        continue;
                    }
                    let (q0, q1, q2, q3, q4) = (
                        quantile(&mut v, 0.0),
                        quantile(&mut v, 0.25),
                        quantile(&mut v, 0.5),
                        quantile(&mut v, 0.75),
                        quantile(&mut v, 1.0),
                    );
                    let c = gi as f64 + (si as f64 - (k - 1.0) / 2.0) * width;
                    let (l, r) = (c - 0.4 * width, c + 0.4 * width);
                    chart
                        .draw_series(std::iter::once(Rectangle::new([(l, q1), (r, q3.max(q1 + 0.004))], col.mix(0.35).filled())))
                        .map_err(super::pe)?;
                    chart.draw_series(std::iter::once(PathElement::new(vec![(l, q2), (r, q2)], col.stroke_width(2)))).map_err(super::pe)?;
                    chart.draw_series(std::iter::once(PathElement::new(vec![(c, q0), (c, q1)], col))).map_err(super::pe)?;
                    chart.draw_series(std::iter::once(PathElement::new(vec![(c, q3), (c, q4)], col))).map_err(super::pe)?;
                }
                chart
                    .draw_series(std::iter::once(PathElement::new(vec![(-1.0, -1.0), (-1.0, -1.0)], col)))
                    .map_err(super::pe)?
                    .label(name.as_str())
                    .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], col.filled()));
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE)
                .border_style(BLACK)
                .draw()
                .map_err(super::pe)?;
        }
    })
}

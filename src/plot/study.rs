//! The detection studies' pictures (`echopipe study`): precision and recall against the
//! sensor's radial position and against sensing duration and SNR, and the envelopes the front
//! end sees at each radial position.

use evaluation::study::{SensingRow, SensingSweep, SensorPosition};
use plotters::prelude::*;
use std::path::Path;

/// Precision and recall against the radial position, with and without the low-pass filter,
/// as `sensor_position.svg` and `.png` in `dir`.
pub fn sensor_position(study: &SensorPosition, dir: &Path) -> anyhow::Result<()> {
    let (hi, lo) = (study.wide_top_hz, study.low_passed_top_hz);
    let rows = &study.rows;
    for ext in ["svg", "png"] {
        let path = dir.join(format!("sensor_position.{ext}"));
        crate::draw_to!(&path, (800, 450), |root| {
            root.fill(&WHITE).map_err(super::pe)?;
            let mut chart = ChartBuilder::on(root)
                .caption("Sensor position in the cross-section", ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(45)
                .build_cartesian_2d(0.0f64..1.0, 0.0..1.05)
                .map_err(super::pe)?;
            chart.configure_mesh().x_desc("radial position r/a").y_desc("precision / recall").draw().map_err(super::pe)?;
            // (label, colour, low-passed?, precision?)
            let series = [
                (format!("precision, band to {hi:.0} Hz"), 1, false, true),
                (format!("recall, band to {hi:.0} Hz"), 0, false, false),
                (format!("precision, low-passed to {lo:.0} Hz"), 1, true, true),
                (format!("recall, low-passed to {lo:.0} Hz"), 0, true, false),
            ];
            for (label, colour, solid, precision) in series {
                let value = |r: &evaluation::study::SensorPositionRow| {
                    let sc = if solid { &r.low_passed } else { &r.wide };
                    if precision { sc.precision() } else { sc.recall() }
                };
                let style = if solid { super::colour(colour).stroke_width(3) } else { super::colour(colour).mix(0.45).stroke_width(2) };
                chart
                    .draw_series(LineSeries::new(rows.iter().map(|r| (r.radius_ratio, value(r))), style))
                    .map_err(super::pe)?
                    .label(label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerLeft)
                .background_style(WHITE)
                .border_style(BLACK)
                .draw()
                .map_err(super::pe)?;
        })?;
    }
    Ok(())
}

/// The middle recording's envelope at each radial position, one row per position, with its
/// detections as dots: the paper's Fig. 4(c), for the wide band (left) and the low-passed one.
pub fn envelopes(study: &SensorPosition, path: &Path) -> anyhow::Result<()> {
    let traces = &study.rows;
    let tops = (study.wide_top_hz, study.low_passed_top_hz);
    let max_xi = traces
        .iter()
        .flat_map(|t| [&t.wide_trace, &t.low_passed_trace])
        .map(|t| t.envelope.len() as f64 * t.metres_per_sample)
        .fold(1.0, f64::max);
    crate::draw_to!(path, (1200, 520), |root| {
        root.fill(&WHITE).map_err(super::pe)?;
        let (left, right) = root.split_horizontally(600);
        for (panel, area, top) in [(0, &left, tops.0), (1, &right, tops.1)] {
            let caption = if panel == 0 { format!("band to {top:.0} Hz") } else { format!("low-passed to {top:.0} Hz") };
            let mut chart = ChartBuilder::on(area)
                .caption(caption, ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(45)
                .build_cartesian_2d(0.0..max_xi, -0.1..traces.len() as f64)
                .map_err(super::pe)?;
            let row_label = |v: &f64| {
                let k = v.round();
                if (v - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < traces.len() {
                    format!("{:.2}", traces[k as usize].radius_ratio)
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
                .map_err(super::pe)?;
            for (row, r) in traces.iter().enumerate() {
                let t = if panel == 0 { &r.wide_trace } else { &r.low_passed_trace };
                let peak = t.envelope.iter().fold(1e-12_f64, |m, &v| m.max(v));
                let y = |v: f64| row as f64 + 0.9 * v / peak;
                chart
                    .draw_series(LineSeries::new(
                        t.envelope.iter().enumerate().map(|(n, &v)| (n as f64 * t.metres_per_sample, y(v))),
                        super::colour(row % 8).stroke_width(1),
                    ))
                    .map_err(super::pe)?;
                let at = |d: f64| t.envelope.get((d / t.metres_per_sample).round() as usize).copied().unwrap_or(0.0);
                chart.draw_series(t.detections.iter().map(|&d| Circle::new((d, y(at(d))), 3, BLACK.filled()))).map_err(super::pe)?;
            }
        }
    })?;
    Ok(())
}

/// Precision and recall against the chirp's duration and against the SNR, as `path` (SVG).
pub fn sensing(rows: &[SensingRow], path: &Path) -> anyhow::Result<()> {
    let panel = |k: SensingSweep| {
        rows.iter().filter(|r| r.sweep == k).map(|r| (r.value, r.score.precision(), r.score.recall())).collect::<Vec<_>>()
    };
    let (dur, snr) = (panel(SensingSweep::Duration), panel(SensingSweep::Snr));
    crate::draw_to!(path, (1100, 450), |root| {
        root.fill(&WHITE).map_err(super::pe)?;
        let (left, right) = root.split_horizontally(550);
        let mut c1 = ChartBuilder::on(&left)
            .caption("Sensing duration", ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d((0.01f64..20.0).log_scale(), 0.0..1.05)
            .map_err(super::pe)?;
        c1.configure_mesh().x_desc("chirp duration (s)").y_desc("precision / recall").draw().map_err(super::pe)?;
        c1.draw_series(LineSeries::new(dur.iter().map(|p| (p.0, p.1)), super::colour(1).stroke_width(2)))
            .map_err(super::pe)?
            .label("precision")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], super::colour(1)));
        c1.draw_series(LineSeries::new(dur.iter().map(|p| (p.0, p.2)), super::colour(0).stroke_width(2)))
            .map_err(super::pe)?
            .label("recall")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], super::colour(0)));
        c1.configure_series_labels().background_style(WHITE).border_style(BLACK).draw().map_err(super::pe)?;
        let mut c2 = ChartBuilder::on(&right)
            .caption("Background noise", ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(-28.0f64..62.0, 0.0..1.05)
            .map_err(super::pe)?;
        c2.configure_mesh().x_desc("SNR (dB)").y_desc("precision / recall").draw().map_err(super::pe)?;
        c2.draw_series(LineSeries::new(snr.iter().map(|p| (p.0, p.1)), super::colour(1).stroke_width(2))).map_err(super::pe)?;
        c2.draw_series(LineSeries::new(snr.iter().map(|p| (p.0, p.2)), super::colour(0).stroke_width(2))).map_err(super::pe)?;
    })?;
    Ok(())
}

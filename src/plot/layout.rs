//! Plan drawing of a network (`echopipe network --svg`).

use petgraph::visit::EdgeRef;
use plotters::prelude::*;
use sim::network::{Network, Route};
use std::path::Path;

/// Draws the layout: pipes as lines whose width follows their diameter (the route in colour,
/// other pipes grey), nodes as dots labelled beside them, and a legend. Nodes without plan
/// coordinates are placed along a line, in order.
pub fn draw(net: &Network, route: &Route, path: &Path) -> anyhow::Result<()> {
    let g = &net.graph;
    let pos: Vec<(f64, f64)> =
        g.node_indices().map(|n| g[n].position.map(|p| (p[0], p[1])).unwrap_or((n.index() as f64 * 10.0, -5.0))).collect();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in &pos {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let pad = 0.1 * (x1 - x0).max(y1 - y0).max(1.0);
    let widest = g.edge_weights().map(|p| p.diameter_m).fold(f64::MIN_POSITIVE, f64::max);
    // 2 px for the narrowest conceivable pipe to 10 px for the layout's widest.
    let width = |d: f64| (2.0 + 8.0 * d / widest).round() as u32;
    crate::draw_to!(path, (900, 600), |root| {
        root.fill(&WHITE).map_err(super::pe)?;
        let mut chart = ChartBuilder::on(root)
            .caption(format!("{} — route {}", net.name, route.label(net)), ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d((x0 - pad)..(x1 + pad), (y0 - pad)..(y1 + pad))
            .map_err(super::pe)?;
        chart.configure_mesh().x_desc("x (m)").y_desc("y (m)").draw().map_err(super::pe)?;
        let (mut route_labelled, mut other_labelled) = (false, false);
        for e in g.edge_references() {
            let (a, b) = (pos[e.source().index()], pos[e.target().index()]);
            let on = route.contains(e.id());
            let col = if on { super::colour(0) } else { super::colour(4) };
            let style = ShapeStyle { color: col.to_rgba(), filled: false, stroke_width: width(e.weight().diameter_m) };
            let s = chart.draw_series(std::iter::once(PathElement::new(vec![a, b], style))).map_err(super::pe)?;
            let first = if on { &mut route_labelled } else { &mut other_labelled };
            if !*first {
                *first = true;
                s.label(if on { "route (width: diameter)" } else { "other pipes" })
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(4)));
            }
        }
        let dot = super::colour(1);
        chart
            .draw_series(g.node_indices().map(|n| {
                let label = format!("{} ({})", g[n].id, g[n].kind.name());
                EmptyElement::at(pos[n.index()])
                    + Circle::new((0, 0), 5, dot.filled())
                    + Text::new(label, (8, -18), ("sans-serif", 13).into_font().color(&BLACK))
            }))
            .map_err(super::pe)?
            .label("node (id, kind)")
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, dot.filled()));
        super::legend(&mut chart, SeriesLabelPosition::LowerRight)?;
    })
}

//! Table II as a chart: joint-space modulation error e_m^JS (mean nMSE, log axis) per method
//! and init as horizontal bars, the paper's value as a black cross where it reports one.

use plotters::coord::Shift;
use plotters::prelude::*;

use latent_dmp::experiments::results::ReproduceResults;

use super::{DrawResult, Plot, font, log_range, method_color};
use crate::report::names::{ordered_methods, ordered_rows, row_label};
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Bars: (label, colour, ours, paper).
pub(crate) struct Table2Plot {
    bars: Vec<(String, RGBColor, f64, Option<f64>)>,
}

/// Builds the chart (`None` when Table II was not run).
pub(crate) fn build(r: &ReproduceResults) -> Option<Table2Plot> {
    if r.table2.is_empty() {
        return None;
    }
    let methods = ordered_methods(r.table2.iter().map(|t| t.method.name()));
    let rows = ordered_rows(r.table2.iter().map(|t| (t.method.name(), t.init.name())));
    let bars = rows
        .iter()
        .filter_map(|(m, i)| {
            let t = r
                .table2
                .iter()
                .find(|t| t.method.name() == *m && t.init.name() == *i)?;
            let mi = methods.iter().position(|x| x == m).unwrap_or(0);
            Some((
                row_label(m, i),
                method_color(m, mi),
                t.e_m_js_mean,
                t.paper_e_m_js_mean,
            ))
        })
        .collect();
    Some(Table2Plot { bars })
}

impl Plot for Table2Plot {
    fn size(&self) -> (u32, u32) {
        (900, 120 + 24 * self.bars.len() as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let n = self.bars.len();
        let xr = log_range(
            self.bars
                .iter()
                .flat_map(|b| [b.2, b.3.unwrap_or(f64::NAN)]),
        );
        let x0 = xr.start;
        // Row k (from the top) is centred at y = n − 1 − k.
        let mut chart = ChartBuilder::on(root)
            .caption("Joint-space modulation error e_m^JS (Table II)", font(20))
            .margin(14)
            .x_label_area_size(45)
            .y_label_area_size(190)
            .build_cartesian_2d(xr.log_scale(), -0.6f64..n as f64 - 0.4)?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .y_labels(0)
            .x_label_formatter(&|v| format!("{v:.0e}"))
            .x_desc("e_m^JS, mean nMSE (log scale); bars: this run, ✕: paper")
            .label_style(font(13))
            .axis_desc_style(font(14))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        let right = Pos::new(HPos::Right, VPos::Center);
        for (k, (label, c, ours, paper)) in self.bars.iter().enumerate() {
            let y = (n - 1 - k) as f64;
            let (px, py) = chart.backend_coord(&(x0, y));
            root.draw(&Text::new(label.clone(), (px - 8, py), font(13).pos(right)))?;
            if ours.is_finite() && *ours > 0.0 {
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(x0, y - 0.38), (*ours, y + 0.38)],
                    c.mix(0.85).filled(),
                )))?;
            }
            if let Some(p) = paper.filter(|p| p.is_finite() && *p > 0.0) {
                chart.draw_series(std::iter::once(Cross::new(
                    (p, y),
                    6,
                    BLACK.stroke_width(3),
                )))?;
            }
        }
        Ok(())
    }
}

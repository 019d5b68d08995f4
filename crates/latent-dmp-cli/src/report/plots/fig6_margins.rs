//! Sensitivity of Fig. 6 to the success margins: mean success ratio (over inits and widths)
//! against the factor applied to every margin, one line per method. Scale 1 is Fig. 6.

use plotters::coord::Shift;
use plotters::prelude::*;

use latent_dmp::experiments::results::ReproduceResults;

use super::{DrawResult, Extent, Plot, font, method_color, side_legend};
use crate::report::names::{method_label, ordered_methods};

/// One method's line.
struct Line {
    label: String,
    color: RGBColor,
    /// `(margin scale, mean ratio)`.
    points: Vec<(f64, f64)>,
}

/// One line per method.
pub(crate) struct MarginsPlot {
    lines: Vec<Line>,
}

/// Mean success ratio per method and margin scale, in the paper's method order, over the
/// finite entries.
pub(crate) fn method_means(r: &ReproduceResults) -> Vec<(String, Vec<(f64, f64)>)> {
    let mut scales: Vec<f64> = r
        .fig6_margins
        .iter()
        .map(|e| e.margin_scale)
        .filter(|s| s.is_finite())
        .collect();
    scales.sort_by(f64::total_cmp);
    scales.dedup();
    ordered_methods(r.fig6_margins.iter().map(|e| e.method.name()))
        .into_iter()
        .map(|m| {
            let pts = scales
                .iter()
                .filter_map(|&s| {
                    let v: Vec<f64> = r
                        .fig6_margins
                        .iter()
                        .filter(|e| e.method.name() == m && e.margin_scale == s)
                        .map(|e| e.success_ratio)
                        .filter(|v| v.is_finite())
                        .collect();
                    (!v.is_empty()).then(|| (s, v.iter().sum::<f64>() / v.len() as f64))
                })
                .collect();
            (m, pts)
        })
        .collect()
}

/// Builds the margins figure (`None` when no margin sensitivity was run).
pub(crate) fn build(r: &ReproduceResults) -> Option<MarginsPlot> {
    if r.fig6_margins.is_empty() {
        return None;
    }
    Some(MarginsPlot {
        lines: method_means(r)
            .into_iter()
            .enumerate()
            .map(|(i, (m, points))| Line {
                label: method_label(&m),
                color: method_color(&m, i),
                points,
            })
            .collect(),
    })
}

impl Plot for MarginsPlot {
    fn size(&self) -> (u32, u32) {
        (980, 560)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let mut ext = Extent::default();
        for Line { points: pts, .. } in &self.lines {
            for &(s, _) in pts {
                ext.add(s, 0.5);
            }
        }
        let (xr, _) = ext.ranges(0.05);
        let (plot_area, legend_area) = root.split_horizontally(800);
        let mut chart = ChartBuilder::on(&plot_area)
            .caption("Success ratio under scaled success margins", font(20))
            .margin(14)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(xr, -0.02f64..1.02)?;
        chart
            .configure_mesh()
            .x_desc("margin scale (1 = Fig. 6 margins)")
            .y_desc("mean success ratio (over inits and widths)")
            .label_style(font(13))
            .axis_desc_style(font(14))
            .light_line_style(RGBColor(238, 238, 238))
            .draw()?;
        for Line {
            color: c,
            points: pts,
            ..
        } in &self.lines
        {
            chart.draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?;
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))?;
        }
        let entries: Vec<(String, RGBColor)> = self
            .lines
            .iter()
            .map(|l| (l.label.clone(), l.color))
            .collect();
        side_legend(&legend_area, (10, 70), &entries)?;
        Ok(())
    }
}

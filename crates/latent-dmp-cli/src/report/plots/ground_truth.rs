//! Generated movements against real ones: hand-space paths (forward distance x and height y
//! of the wrist relative to the shoulder, metres, equal scale) of one held-out movement per
//! set: the real movement (black), the model's task-conditioned movement (red) and the
//! baselines (nearest task copy, blend, calibrated blend, joint-space DMP, mean of the
//! training movements).

use plotters::coord::Shift;
use plotters::prelude::*;

use latent_dmp::experiments::ground_truth::GroundTruthFigure;
use latent_dmp::experiments::results::{P3, ReproduceResults};

use super::{DrawResult, Extent, Plot, font};

/// The figure's data: one panel per set.
pub(crate) struct GroundTruthPlot<'a> {
    panels: &'a [GroundTruthFigure],
}

/// Builds the figure (`None` when the benchmark did not run).
pub(crate) fn build(r: &ReproduceResults) -> Option<GroundTruthPlot<'_>> {
    let p = &r.ground_truth.figures;
    (!p.is_empty()).then_some(GroundTruthPlot { panels: p })
}

fn xy(t: &[P3]) -> Vec<(f64, f64)> {
    t.iter()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .map(|p| (p[0], p[1]))
        .collect()
}

/// Colour, width, dashed and legend text of a path.
fn style(name: &str) -> (RGBColor, u32, bool, &'static str) {
    match name {
        "real" => (BLACK, 3, false, "real held-out movement"),
        "generated" => (RGBColor(214, 39, 40), 3, false, "model, task-conditioned"),
        "nearest_task_copy" => (RGBColor(120, 120, 120), 2, true, "nearest task copy"),
        "blend" => (RGBColor(31, 90, 220), 2, true, "blend (task λ)"),
        "calibrated_blend" => (RGBColor(30, 150, 50), 2, false, "calibrated blend"),
        "registered_blend" => (RGBColor(140, 86, 75), 2, false, "registered blend"),
        "joint_dmp" => (RGBColor(148, 103, 189), 2, true, "joint-space DMP"),
        "mean_demo" => (
            RGBColor(255, 127, 14),
            2,
            true,
            "mean of the training movements",
        ),
        _ => (RGBColor(23, 170, 190), 1, true, "other"),
    }
}

impl Plot for GroundTruthPlot<'_> {
    fn size(&self) -> (u32, u32) {
        (560 * self.panels.len().max(1) as u32, 600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let root = root.titled(
            "Generated movements against the real held-out movement (wrist, sagittal view)",
            font(18),
        )?;
        let areas = root.split_evenly((1, self.panels.len().max(1)));
        for (area, p) in areas.iter().zip(self.panels) {
            let mut ext = Extent::default();
            for (_, t) in &p.paths {
                for (x, y) in xy(t) {
                    ext.add(x, y);
                }
            }
            let (xr, yr) = ext.equal_ranges(0.08, 560.0 - 90.0, 600.0 - 130.0);
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!(
                        "{}: {} (h = {:.3} m), {} {}",
                        p.set, p.held_out, p.task_value, p.method, p.init
                    ),
                    font(14),
                )
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(55)
                .build_cartesian_2d(xr, yr)?;
            chart
                .configure_mesh()
                .x_desc("forward distance from the shoulder x [m]")
                .y_desc("height relative to the shoulder y [m]")
                .label_style(font(12))
                .axis_desc_style(font(13))
                .light_line_style(RGBColor(240, 240, 240))
                .draw()?;
            for (name, t) in &p.paths {
                let (c, w, dashed, label) = style(name);
                let pts = xy(t);
                let s = if dashed {
                    chart.draw_series(DashedLineSeries::new(pts, 6, 4, c.stroke_width(w)))?
                } else {
                    chart.draw_series(LineSeries::new(pts, c.stroke_width(w)))?
                };
                s.label(label).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(w))
                });
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerRight)
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(160, 160, 160))
                .label_font(font(12))
                .draw()?;
        }
        Ok(())
    }
}

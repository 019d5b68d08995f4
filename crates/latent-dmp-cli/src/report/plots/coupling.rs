//! Obstacle avoidance on the arm: a few scenes projected onto the task plane (base y
//! horizontal, height z), each with its sphere's outline (a circle of its radius), the
//! unperturbed flange path (dashed) and the coupled path of every method.

use plotters::coord::Shift;
use plotters::prelude::*;

use latent_dmp::experiments::results::{CouplingFigureScene, ReproduceResults};

use super::{DrawResult, Extent, Plot, font, method_color};

/// The figure's data.
pub(crate) struct CouplingPlot<'a> {
    scenes: &'a [CouplingFigureScene],
}

/// Builds the figure (`None` without scenes).
pub(crate) fn build(r: &ReproduceResults) -> Option<CouplingPlot<'_>> {
    (!r.coupling.figure.is_empty()).then_some(CouplingPlot {
        scenes: &r.coupling.figure,
    })
}

impl Plot for CouplingPlot<'_> {
    fn size(&self) -> (u32, u32) {
        (360 * self.scenes.len().max(1) as u32 + 40, 560)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let panels = root.split_evenly((1, self.scenes.len().max(1)));
        for (k, (scene, area)) in self.scenes.iter().zip(panels.iter()).enumerate() {
            let mut ext = Extent::default();
            let (cy, cz, r) = (scene.centre[1], scene.centre[2], scene.radius);
            ext.add(cy - r, cz - r);
            ext.add(cy + r, cz + r);
            for (_, free, coupled) in &scene.paths {
                for p in free.iter().chain(coupled) {
                    ext.add(p[1], p[2]);
                }
            }
            let (xr, yr) = ext.equal_ranges(0.08, 320.0, 470.0);
            let mut chart = ChartBuilder::on(area)
                .caption(format!("scene {}", scene.scene), font(16))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(if k == 0 { 55 } else { 40 })
                .build_cartesian_2d(xr, yr)?;
            chart
                .configure_mesh()
                .x_desc("y (m)")
                .y_desc("height z (m)")
                .label_style(font(12))
                .axis_desc_style(font(13))
                .light_line_style(RGBColor(238, 238, 238))
                .draw()?;
            let outline: Vec<(f64, f64)> = (0..=72)
                .map(|i| {
                    let a = i as f64 / 72.0 * std::f64::consts::TAU;
                    (cy + r * a.cos(), cz + r * a.sin())
                })
                .collect();
            chart.draw_series(std::iter::once(Polygon::new(
                outline.clone(),
                RGBColor(160, 160, 160).mix(0.35).filled(),
            )))?;
            chart.draw_series(LineSeries::new(outline, RGBColor(90, 90, 90)))?;
            if let Some((_, free, _)) = scene.paths.first() {
                let pts: Vec<(f64, f64)> = free.iter().map(|p| (p[1], p[2])).collect();
                chart.draw_series(DashedLineSeries::new(
                    pts,
                    6,
                    4,
                    RGBColor(120, 120, 120).stroke_width(2),
                ))?;
            }
            for (i, (name, _, coupled)) in scene.paths.iter().enumerate() {
                let color = method_color(name, i + 3);
                let s = chart.draw_series(LineSeries::new(
                    coupled.iter().map(|p| (p[1], p[2])),
                    color.stroke_width(2),
                ))?;
                if k == 0 {
                    s.label(name.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                    });
                }
            }
            if k == 0 {
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::LowerRight)
                    .background_style(WHITE.mix(0.85))
                    .border_style(RGBColor(160, 160, 160))
                    .label_font(font(12))
                    .draw()?;
            }
        }
        Ok(())
    }
}

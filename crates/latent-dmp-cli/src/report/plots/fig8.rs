//! Fig. 8: selected latent spaces. Background: log GP predictive variance (light = low
//! variance, i.e. high confidence; dark = high variance); dots: latent points coloured by punch
//! as in Fig. 7 (under the lines); yellow line: DMP learned on the first punch; dark grey lines: the DMP
//! modulated to the other punches.

use plotters::coord::Shift;
use plotters::prelude::*;

use latent_dmp::experiments::results::{LatentMap, ReproduceResults, VarianceGrid};

use super::fig7::draw_scatter;
use super::{DrawResult, Extent, Plot, finite2, font};
use crate::report::names::{num, row_label};

/// Fig. 8 panels.
pub(crate) struct Fig8Plot<'a> {
    maps: &'a [LatentMap],
}

/// Builds Fig. 8 (`None` when no latent map was recorded).
pub(crate) fn build(r: &ReproduceResults) -> Option<Fig8Plot<'_>> {
    (!r.fig8.is_empty()).then_some(Fig8Plot { maps: &r.fig8 })
}

/// Grid cells `(x0, y0, x1, y1, log variance)` with valid, finite values.
fn grid_cells(g: &VarianceGrid) -> Vec<(f64, f64, f64, f64, f64)> {
    if g.nx == 0 || g.ny == 0 || g.log_variance.len() != g.nx * g.ny {
        return Vec::new();
    }
    let step = |lo: f64, hi: f64, n: usize| {
        if n > 1 {
            (hi - lo) / (n - 1) as f64
        } else {
            (hi - lo).max(1e-9)
        }
    };
    let (dx, dy) = (step(g.x_min, g.x_max, g.nx), step(g.y_min, g.y_max, g.ny));
    let mut out = Vec::with_capacity(g.nx * g.ny);
    for iy in 0..g.ny {
        for ix in 0..g.nx {
            let v = g.log_variance[iy * g.nx + ix];
            let (x, y) = (g.x_min + ix as f64 * dx, g.y_min + iy as f64 * dy);
            if v.is_finite() && x.is_finite() && y.is_finite() {
                out.push((x - dx / 2.0, y - dy / 2.0, x + dx / 2.0, y + dy / 2.0, v));
            }
        }
    }
    out
}

impl Plot for Fig8Plot<'_> {
    fn size(&self) -> (u32, u32) {
        (
            560 * self.maps.len().clamp(1, 3) as u32,
            60 + 520 * (self.maps.len() as u32).div_ceil(3),
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let cols = self.maps.len().clamp(1, 3);
        let rows = self.maps.len().div_ceil(cols);
        let root = root.titled("Latent spaces with learned and modulated DMPs", font(20))?;
        let letters = ["(a)", "(b)", "(c)", "(d)", "(e)", "(f)"];
        for (k, (area, m)) in root
            .split_evenly((rows, cols))
            .iter()
            .zip(self.maps)
            .enumerate()
        {
            let cells = grid_cells(&m.grid);
            let mut ext = Extent::default();
            ext.add_all(&m.scatter.points);
            ext.add_all(&m.learned);
            for t in &m.modulated {
                ext.add_all(t);
            }
            for c in &cells {
                ext.add(c.0, c.1);
                ext.add(c.2, c.3);
            }
            let (xr, yr) = ext.ranges(0.0);
            let letter = letters.get(k).copied().unwrap_or("");
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!(
                        "{letter} {}, e_m^JS = {}",
                        row_label(m.method.name(), m.init.name()),
                        num(m.e_m_js_mean)
                    ),
                    font(16),
                )
                .margin(10)
                .x_label_area_size(32)
                .y_label_area_size(48)
                .build_cartesian_2d(xr, yr)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels(5)
                .y_labels(5)
                .label_style(font(13))
                .draw()?;
            let (lo, hi) = cells
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), c| {
                    (a.min(c.4), b.max(c.4))
                });
            chart.draw_series(cells.iter().map(|c| {
                let t = if hi > lo { (c.4 - lo) / (hi - lo) } else { 0.0 };
                let g = (250.0 - 170.0 * t).round() as u8;
                Rectangle::new([(c.0, c.1), (c.2, c.3)], RGBColor(g, g, g).filled())
            }))?;
            draw_scatter(&mut chart, &m.scatter, false)?;
            let grey = RGBColor(64, 64, 64);
            for t in &m.modulated {
                let pts: Vec<(f64, f64)> = t
                    .iter()
                    .filter(|p| finite2(p))
                    .map(|p| (p[0], p[1]))
                    .collect();
                chart.draw_series(LineSeries::new(pts, grey.stroke_width(2)))?;
            }
            let learned: Vec<(f64, f64)> = m
                .learned
                .iter()
                .filter(|p| finite2(p))
                .map(|p| (p[0], p[1]))
                .collect();
            chart.draw_series(LineSeries::new(
                learned.clone(),
                RGBColor(90, 70, 0).stroke_width(5),
            ))?;
            chart.draw_series(LineSeries::new(
                learned,
                RGBColor(255, 210, 0).stroke_width(3),
            ))?;
        }
        Ok(())
    }
}

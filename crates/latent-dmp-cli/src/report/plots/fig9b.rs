//! Fig. 9(b): punch-hand trajectories of DMPs interpolated in the SS-GPLVM latent space.
//! Axes: forward distance (x, `hand[0]`) and height (y, `hand[1]`) of the hand relative to
//! the shoulder, in metres, equal scale. Original high and very low punches as black dots,
//! the low punch as grey dots, the DMP learned on the high punch as blue crosses, the DMP
//! modulated to the very low punch as red crosses, interpolated punches as dashed lines
//! (colour from blue, λ = 0, to red, λ = 1).

use plotters::coord::Shift;
use plotters::prelude::*;

use latent_dmp::experiments::results::{Fig9b, P3, ReproduceResults};

use super::{DrawResult, Extent, Plot, font};

/// Fig. 9(b) data.
pub(crate) struct Fig9bPlot<'a> {
    data: &'a Fig9b,
}

/// Builds Fig. 9(b) (`None` when no hand trajectory was recorded).
pub(crate) fn build(r: &ReproduceResults) -> Option<Fig9bPlot<'_>> {
    let d = &r.fig9b;
    (!(d.interpolants.is_empty()
        && d.originals.is_empty()
        && d.dmp_learned.is_empty()
        && d.dmp_modulated.is_empty()))
    .then_some(Fig9bPlot { data: d })
}

/// Forward and height coordinates of the finite points.
fn xy(t: &[P3]) -> Vec<(f64, f64)> {
    t.iter()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .map(|p| (p[0], p[1]))
        .collect()
}

fn lambda_color(l: f64) -> RGBColor {
    let t = if l.is_finite() {
        l.clamp(0.0, 1.0)
    } else {
        0.5
    };
    let mix = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    RGBColor(mix(31.0, 214.0), mix(90.0, 39.0), mix(220.0, 40.0))
}

impl Plot for Fig9bPlot<'_> {
    fn size(&self) -> (u32, u32) {
        (900, 680)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let d = self.data;
        let mut ext = Extent::default();
        let all = d
            .originals
            .iter()
            .map(|o| &o.hand)
            .chain(d.interpolants.iter().map(|i| &i.hand))
            .chain([&d.dmp_learned, &d.dmp_modulated]);
        for t in all {
            for (x, y) in xy(t) {
                ext.add(x, y);
            }
        }
        let (xr, yr) = ext.equal_ranges(0.06, 900.0 - 110.0, 680.0 - 110.0);
        let mut chart = ChartBuilder::on(root)
            .caption("Punch-hand trajectories of interpolated DMPs", font(20))
            .margin(14)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(xr, yr)?;
        chart
            .configure_mesh()
            .x_desc("forward distance from the shoulder x [m]")
            .y_desc("height relative to the shoulder y [m]")
            .label_style(font(13))
            .axis_desc_style(font(14))
            .light_line_style(RGBColor(240, 240, 240))
            .draw()?;
        for (k, it) in d.interpolants.iter().enumerate() {
            let c = lambda_color(it.lambda);
            let s =
                chart.draw_series(DashedLineSeries::new(xy(&it.hand), 7, 4, c.stroke_width(2)))?;
            if k == 0 {
                s.label("interpolated DMPs (λ: blue 0 → red 1)")
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                    });
            }
        }
        let mut grey_done = false;
        let mut black_done = false;
        for o in &d.originals {
            let l = o.label.to_lowercase();
            let is_low = l.contains("low") && !l.contains("very");
            let c = if is_low {
                RGBColor(150, 150, 150)
            } else {
                BLACK
            };
            let s = chart.draw_series(
                xy(&o.hand)
                    .into_iter()
                    .map(|p| Circle::new(p, 3, c.filled())),
            )?;
            let first = if is_low { !grey_done } else { !black_done };
            if first {
                let text = if is_low {
                    "original low punch"
                } else {
                    "original high / very low punches"
                };
                s.label(text)
                    .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.filled()));
                if is_low {
                    grey_done = true;
                } else {
                    black_done = true;
                }
            }
        }
        for (t, c, label) in [
            (
                &d.dmp_learned,
                RGBColor(31, 90, 220),
                "DMP learned on the high punch",
            ),
            (
                &d.dmp_modulated,
                RGBColor(214, 39, 40),
                "DMP modulated to the very low punch",
            ),
        ] {
            if t.is_empty() {
                continue;
            }
            chart
                .draw_series(
                    xy(t)
                        .into_iter()
                        .map(|p| Cross::new(p, 5, c.stroke_width(2))),
                )?
                .label(label)
                .legend(move |(x, y)| Cross::new((x + 10, y), 5, c.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font(font(13))
            .draw()?;
        Ok(())
    }
}

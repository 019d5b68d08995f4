//! Fig. 5: the arm data set in task space — demonstrated movements as blue points, the
//! movements to interpolate as red points.

use plotters::coord::Shift;
use plotters::prelude::*;

use latent_dmp::experiments::results::{Fig5, ReproduceResults};

use super::{DrawResult, Extent, Plot, finite2, font};

/// Fig. 5 data.
pub(crate) struct Fig5Plot<'a> {
    data: &'a Fig5,
}

/// Builds Fig. 5 (`None` when the data set was not recorded).
pub(crate) fn build(r: &ReproduceResults) -> Option<Fig5Plot<'_>> {
    (!(r.fig5.demos.is_empty() && r.fig5.targets.is_empty())).then_some(Fig5Plot { data: &r.fig5 })
}

impl Plot for Fig5Plot<'_> {
    fn size(&self) -> (u32, u32) {
        (820, 620)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let d = self.data;
        let mut ext = Extent::default();
        for t in d.demos.iter().chain(&d.targets) {
            ext.add_all(t);
        }
        let (xr, yr) = ext.ranges(0.06);
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!(
                    "Arm data set in task space (interpolation width {})",
                    d.width
                ),
                font(20),
            )
            .margin(14)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(xr, yr)?;
        chart
            .configure_mesh()
            .x_desc("x (horizontal position)")
            .y_desc("y (height)")
            .label_style(font(13))
            .axis_desc_style(font(15))
            .light_line_style(RGBColor(238, 238, 238))
            .draw()?;
        let blue = RGBColor(31, 90, 220);
        let red = RGBColor(214, 39, 40);
        for (set, color, label) in [
            (&d.demos, blue, "demonstrations"),
            (&d.targets, red, "to interpolate"),
        ] {
            for (k, t) in set.iter().enumerate() {
                let s = chart.draw_series(
                    t.iter()
                        .filter(|p| finite2(p))
                        .map(|p| Circle::new((p[0], p[1]), 3, color.filled())),
                )?;
                if k == 0 {
                    s.label(label)
                        .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
                }
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font(font(14))
            .draw()?;
        Ok(())
    }
}

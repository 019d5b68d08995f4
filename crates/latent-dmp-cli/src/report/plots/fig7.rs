//! Fig. 7: the six initialisations of the punch data's latent points (first two dimensions),
//! coloured by punch — green: high, blue: low, red: very low (the paper's colours).

use plotters::coord::Shift;
use plotters::prelude::*;

use latent_dmp::experiments::results::{LatentScatter, ReproduceResults};

use super::{DrawResult, Extent, Plot, finite2, font, punch_color};
use crate::report::names::init_label;

/// Fig. 7 panels.
pub(crate) struct Fig7Plot<'a> {
    panels: &'a [LatentScatter],
}

/// Builds Fig. 7 (`None` when no initialisation was recorded).
pub(crate) fn build(r: &ReproduceResults) -> Option<Fig7Plot<'_>> {
    (!r.fig7.is_empty()).then_some(Fig7Plot { panels: &r.fig7 })
}

/// Draws latent points coloured by sequence onto a chart; returns nothing.
pub(crate) fn draw_scatter<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    s: &LatentScatter,
    legend: bool,
) -> DrawResult<DB> {
    let n_seq = s
        .labels
        .len()
        .max(s.sequence.iter().map(|&k| k + 1).max().unwrap_or(0));
    for seq in 0..n_seq {
        let label = s
            .labels
            .get(seq)
            .cloned()
            .unwrap_or_else(|| format!("sequence {}", seq + 1));
        let c = punch_color(&label, seq);
        let series = chart.draw_series(
            s.points
                .iter()
                .zip(&s.sequence)
                .filter(|(p, k)| **k == seq && finite2(p))
                .map(|(p, _)| Circle::new((p[0], p[1]), 4, c.filled())),
        )?;
        if legend {
            series
                .label(label)
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.filled()));
        }
    }
    Ok(())
}

impl Plot for Fig7Plot<'_> {
    fn size(&self) -> (u32, u32) {
        let cols = self.panels.len().min(3) as u32;
        let rows = (self.panels.len() as u32).div_ceil(cols.max(1));
        (380 * cols.max(1), 60 + 340 * rows)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let cols = self.panels.len().clamp(1, 3);
        let rows = self.panels.len().div_ceil(cols);
        let root = root.titled(
            "Initialisations of the punch data's latent points",
            font(20),
        )?;
        for (k, (area, s)) in root
            .split_evenly((rows, cols))
            .iter()
            .zip(self.panels)
            .enumerate()
        {
            let mut ext = Extent::default();
            ext.add_all(&s.points);
            let (xr, yr) = ext.ranges(0.08);
            let mut chart = ChartBuilder::on(area)
                .caption(init_label(s.init.name()), font(17))
                .margin(10)
                .x_label_area_size(30)
                .y_label_area_size(45)
                .build_cartesian_2d(xr, yr)?;
            chart
                .configure_mesh()
                .x_labels(5)
                .y_labels(5)
                .label_style(font(13))
                .light_line_style(RGBColor(240, 240, 240))
                .draw()?;
            draw_scatter(&mut chart, s, k == 0)?;
            if k == 0 && !s.points.is_empty() {
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::UpperRight)
                    .background_style(WHITE.mix(0.85))
                    .border_style(RGBColor(160, 160, 160))
                    .label_font(font(12))
                    .draw()?;
            }
        }
        Ok(())
    }
}

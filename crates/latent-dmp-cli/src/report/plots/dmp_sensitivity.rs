//! The DMP sensitivity study: SS-GPLVM modulation error e_m^JS (left) and reproduction nMSE
//! (right) against the number of basis functions, one line per derivative estimator; both
//! are means over the initialisations.

use plotters::coord::Shift;
use plotters::prelude::*;

use latent_dmp::experiments::dmp_sensitivity::{ConfigSummary, summarise};
use latent_dmp::experiments::results::ReproduceResults;

use super::{DrawResult, Plot, font, log_range, series_color};

/// One estimator's curve: its name and `(n_basis, e_m^JS mean, reproduction nMSE)` points.
type Curve = (String, Vec<(f64, f64, f64)>);

/// One curve per derivative estimator.
pub(crate) struct SensitivityPlot {
    curves: Vec<Curve>,
}

/// Builds the figure (`None` when the study was not run).
pub(crate) fn build(r: &ReproduceResults) -> Option<SensitivityPlot> {
    let summaries = summarise(&r.dmp_sensitivity);
    let base = summaries.first()?;
    // The n_basis sweep: every set that differs from the first only in estimator and n_basis.
    let same_rest = |s: &ConfigSummary| {
        s.width_overlap == base.width_overlap
            && s.substeps == base.substeps
            && s.degenerate_rel == base.degenerate_rel
    };
    let mut curves: Vec<Curve> = Vec::new();
    for s in summaries.iter().filter(|s| same_rest(s)) {
        if !(s.ss_mean.is_finite() && s.ss_mean > 0.0 && s.ss_reproduction > 0.0) {
            continue;
        }
        let p = (s.n_basis as f64, s.ss_mean, s.ss_reproduction);
        match curves.iter_mut().find(|(n, _)| *n == s.derivatives) {
            Some((_, v)) => v.push(p),
            None => curves.push((s.derivatives.clone(), vec![p])),
        }
    }
    for (_, v) in &mut curves {
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    (!curves.is_empty()).then_some(SensitivityPlot { curves })
}

impl Plot for SensitivityPlot {
    fn size(&self) -> (u32, u32) {
        (1100, 480)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let root = root.titled(
            "DMP learning parameters: SS-GPLVM, mean over initialisations",
            font(20),
        )?;
        let (left, right) = root.split_horizontally(550);
        let nb = self.curves.iter().flat_map(|(_, v)| v.iter().map(|p| p.0));
        let (lo, hi) = nb.fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
        let xr = (lo - 2.0)..(hi + 2.0);
        for (area, title, pick, ydesc) in [
            (
                &left,
                "modulation error (Table II measure)",
                1usize,
                "e_m^JS (mean nMSE)",
            ),
            (
                &right,
                "reproduction of the learned sequence",
                2usize,
                "reproduction nMSE (latent)",
            ),
        ] {
            let get = |p: &(f64, f64, f64)| if pick == 1 { p.1 } else { p.2 };
            let yr = log_range(self.curves.iter().flat_map(|(_, v)| v.iter().map(get)));
            let mut chart = ChartBuilder::on(area)
                .caption(title, font(16))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(65)
                .build_cartesian_2d(xr.clone(), yr.log_scale())?;
            chart
                .configure_mesh()
                .x_desc("basis functions n")
                .y_desc(ydesc)
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .label_style(font(13))
                .axis_desc_style(font(14))
                .light_line_style(RGBColor(240, 240, 240))
                .draw()?;
            for (i, (name, v)) in self.curves.iter().enumerate() {
                let c = series_color(i);
                let pts: Vec<(f64, f64)> = v.iter().map(|p| (p.0, get(p))).collect();
                chart
                    .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))?
                    .label(name.clone())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
                    });
                chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))?;
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(160, 160, 160))
                .label_font(font(13))
                .draw()?;
        }
        Ok(())
    }
}

//! Fig. 9(a): influence of the simple sequence prior's settings. Left: the templates as
//! latent curves; right: SS-GPLVM joint-space modulation error e_m^JS (mean) against the
//! prior's noise variance σ² on log-log axes, one line per template.

use plotters::coord::Shift;
use plotters::prelude::*;

use latent_dmp::experiments::results::{P2, ReproduceResults};

use super::{DrawResult, Extent, Plot, finite2, font, log_range, series_color};

/// Fig. 9(a) data.
pub(crate) struct Fig9aPlot<'a> {
    templates: &'a [(String, Vec<P2>)],
    /// Per template: (name, [(σ², mean e_m^JS)]).
    curves: Vec<(String, Vec<(f64, f64)>)>,
}

/// Builds Fig. 9(a) (`None` when the σ² sweep was not run).
pub(crate) fn build(r: &ReproduceResults) -> Option<Fig9aPlot<'_>> {
    if r.fig9a.is_empty() && r.fig9b.templates.is_empty() {
        return None;
    }
    let mut names: Vec<String> = r.fig9b.templates.iter().map(|(n, _)| n.clone()).collect();
    for e in &r.fig9a {
        if !names.contains(&e.template) {
            names.push(e.template.clone());
        }
    }
    let curves = names
        .into_iter()
        .map(|n| {
            let mut pts: Vec<(f64, f64)> = r
                .fig9a
                .iter()
                .filter(|e| e.template == n)
                .map(|e| (e.sigma2, e.e_m_js_mean))
                .filter(|(s, e)| s.is_finite() && *s > 0.0 && e.is_finite() && *e > 0.0)
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            (n, pts)
        })
        .collect();
    Some(Fig9aPlot {
        templates: &r.fig9b.templates,
        curves,
    })
}

fn template_index(curves: &[(String, Vec<(f64, f64)>)], name: &str) -> usize {
    curves.iter().position(|(n, _)| n == name).unwrap_or(0)
}

impl Plot for Fig9aPlot<'_> {
    fn size(&self) -> (u32, u32) {
        (1100, 520)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let root = root.titled("SS-GPLVM: choice of template and of σ²", font(20))?;
        let (left, right) = root.split_horizontally(480);
        // Left: templates.
        let mut ext = Extent::default();
        for (_, t) in self.templates {
            ext.add_all(t);
        }
        let (xr, yr) = ext.ranges(0.08);
        let mut chart = ChartBuilder::on(&left)
            .caption("template curves", font(16))
            .margin(12)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(xr, yr)?;
        chart
            .configure_mesh()
            .x_desc("z₁")
            .y_desc("z₂")
            .label_style(font(13))
            .axis_desc_style(font(14))
            .light_line_style(RGBColor(240, 240, 240))
            .draw()?;
        for (name, t) in self.templates {
            let c = series_color(template_index(&self.curves, name));
            let pts: Vec<(f64, f64)> = t
                .iter()
                .filter(|p| finite2(p))
                .map(|p| (p[0], p[1]))
                .collect();
            chart.draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))?;
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 2, c.filled())))?;
        }
        // Right: e_m^JS vs σ².
        let xr = log_range(self.curves.iter().flat_map(|(_, p)| p.iter().map(|q| q.0)));
        let yr = log_range(self.curves.iter().flat_map(|(_, p)| p.iter().map(|q| q.1)));
        let mut chart = ChartBuilder::on(&right)
            .caption("modulation error against σ²", font(16))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(65)
            .build_cartesian_2d(xr.log_scale(), yr.log_scale())?;
        chart
            .configure_mesh()
            .x_desc("σ² of the sequence prior")
            .y_desc("e_m^JS (mean nMSE)")
            .x_label_formatter(&|v| format!("{v:.0e}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .label_style(font(13))
            .axis_desc_style(font(14))
            .light_line_style(RGBColor(240, 240, 240))
            .draw()?;
        for (i, (name, pts)) in self.curves.iter().enumerate() {
            let c = series_color(i);
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?
                .label(name.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
                });
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))?;
        }
        if !self.curves.is_empty() {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(160, 160, 160))
                .label_font(font(13))
                .draw()?;
        }
        Ok(())
    }
}

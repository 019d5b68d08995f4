//! Learning curves of the policy-improvement benchmark: the task error of the search mean
//! (cm, log scale) against the exploration rollouts, median and quartile band over the
//! seeds, one panel per task (arm via-point, outside the family, punch target).

use plotters::coord::Shift;
use plotters::prelude::*;

use latent_dmp::experiments::policy_improvement::Quartiles;
use latent_dmp::experiments::results::ReproduceResults;

use super::{DrawResult, Plot, font};

/// One curve: its label and quartiles per update (rollouts per update).
type Curve = (String, Vec<Quartiles>, usize);

/// The figure's data: (panel title, curves).
pub(crate) struct PolicyPlot {
    panels: Vec<(String, Vec<Curve>)>,
}

/// Builds the figure (`None` when the benchmark did not run).
pub(crate) fn build(r: &ReproduceResults) -> Option<PolicyPlot> {
    let p = &r.policy_improvement;
    let arm = p.arm.as_ref()?;
    let k = arm.config.pibb.rollouts_per_update;
    let curves = |rows: &[latent_dmp::experiments::policy_improvement::SpaceResult]| {
        rows.iter()
            .map(|s| (s.space.clone(), s.curve.clone(), k))
            .collect::<Vec<_>>()
    };
    let mut panels = vec![
        ("arm via-point".to_string(), curves(&arm.via_point)),
        (
            "arm, outside the latent family".to_string(),
            curves(&arm.outside),
        ),
    ];
    if let Some(t) = &p.punch {
        panels.push((
            "punch target".to_string(),
            vec![("ss-gplvm".to_string(), t.curve.clone(), k)],
        ));
    }
    Some(PolicyPlot { panels })
}

fn colour(name: &str) -> RGBColor {
    match name {
        "ss-gplvm" => RGBColor(214, 39, 40),
        "pca" => RGBColor(31, 90, 220),
        "joint" => RGBColor(60, 60, 60),
        "ss-gplvm+residual" => RGBColor(255, 127, 14),
        "pca+residual" => RGBColor(30, 150, 50),
        _ => RGBColor(148, 103, 189),
    }
}

/// Error in cm, floored for the log axis.
fn cm(x: f64) -> f64 {
    (100.0 * x).max(1e-3)
}

impl Plot for PolicyPlot {
    fn size(&self) -> (u32, u32) {
        (480 * self.panels.len().max(1) as u32, 440)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let root = root.titled(
            "Learning by trial: task error of the search mean (median and quartiles over seeds)",
            font(18),
        )?;
        let areas = root.split_evenly((1, self.panels.len().max(1)));
        for (area, (title, curves)) in areas.iter().zip(&self.panels) {
            let x_max = curves
                .iter()
                .map(|(_, c, k)| (c.len().saturating_sub(1) * k) as f64)
                .fold(1.0, f64::max);
            let vals = curves
                .iter()
                .flat_map(|(_, c, _)| c.iter().flat_map(|q| [q.q1, q.q3]))
                .filter(|v| v.is_finite());
            let (lo, hi) = vals.fold((f64::INFINITY, 0.0f64), |(a, b), v| {
                (a.min(cm(v)), b.max(cm(v)))
            });
            let (lo, hi) = if lo.is_finite() && hi > lo {
                (lo * 0.8, hi * 1.25)
            } else {
                (0.1, 100.0)
            };
            let mut chart = ChartBuilder::on(area)
                .caption(title, font(14))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(55)
                .build_cartesian_2d(0.0..x_max, (lo..hi).log_scale())?;
            chart
                .configure_mesh()
                .x_desc("exploration rollouts")
                .y_desc("task error [cm]")
                .label_style(font(12))
                .axis_desc_style(font(13))
                .light_line_style(RGBColor(240, 240, 240))
                .draw()?;
            for (name, c, k) in curves {
                let col = colour(name);
                let pts = |f: fn(&Quartiles) -> f64| -> Vec<(f64, f64)> {
                    c.iter()
                        .enumerate()
                        .filter(|(_, q)| f(q).is_finite())
                        .map(|(u, q)| ((u * k) as f64, cm(f(q))))
                        .collect()
                };
                let mut band = pts(|q| q.q3);
                band.extend(pts(|q| q.q1).into_iter().rev());
                if band.len() > 2 {
                    chart.draw_series(std::iter::once(Polygon::new(band, col.mix(0.18))))?;
                }
                let label = name.clone();
                chart
                    .draw_series(LineSeries::new(pts(|q| q.median), col.stroke_width(2)))?
                    .label(label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2))
                    });
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(160, 160, 160))
                .label_font(font(12))
                .draw()?;
        }
        Ok(())
    }
}

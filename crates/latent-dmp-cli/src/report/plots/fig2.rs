//! Fig. 2: interpolated arm movements in task space (horizontal position x, height y of the
//! end effector). (a) DMP learned and modulated in joint space, (b) in the SS-GPLVM latent
//! space; ground truth in black (dashed), generated movements in red. A second figure shows
//! the seven joint angles over time for the ground truth and both DMPs.

use plotters::coord::Shift;
use plotters::prelude::*;

use latent_dmp::experiments::results::{Fig2, P2, ReproduceResults};

use super::{DrawResult, Extent, Plot, finite2, font, series_color};

/// Task-space panels.
pub(crate) struct Fig2Plot<'a> {
    data: &'a Fig2,
}

/// Builds the task-space figure (`None` when no trajectories were recorded).
pub(crate) fn build(r: &ReproduceResults) -> Option<Fig2Plot<'_>> {
    let d = &r.fig2;
    (!(d.ground_truth.is_empty() && d.joint.is_empty() && d.ss_gplvm.is_empty()))
        .then_some(Fig2Plot { data: d })
}

fn finite_path(t: &[P2]) -> Vec<(f64, f64)> {
    t.iter()
        .filter(|p| finite2(p))
        .map(|p| (p[0], p[1]))
        .collect()
}

impl Plot for Fig2Plot<'_> {
    fn size(&self) -> (u32, u32) {
        (1100, 560)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let d = self.data;
        let mut ext = Extent::default();
        for set in [&d.ground_truth, &d.joint, &d.ss_gplvm] {
            for t in set {
                ext.add_all(t);
            }
        }
        let (xr, yr) = ext.ranges(0.05);
        let root = root.titled(
            &format!(
                "Interpolated arm movements in task space (width {})",
                d.width
            ),
            font(20),
        )?;
        let panels = root.split_evenly((1, 2));
        let sets = [
            ("(a) DMP in joint space", &d.joint),
            ("(b) DMP in SS-GPLVM latent space", &d.ss_gplvm),
        ];
        for (area, (title, generated)) in panels.iter().zip(sets) {
            let mut chart = ChartBuilder::on(area)
                .caption(title, font(17))
                .margin(12)
                .x_label_area_size(45)
                .y_label_area_size(60)
                .build_cartesian_2d(xr.clone(), yr.clone())?;
            chart
                .configure_mesh()
                .x_desc("x (horizontal position)")
                .y_desc("y (height)")
                .label_style(font(13))
                .axis_desc_style(font(14))
                .light_line_style(RGBColor(238, 238, 238))
                .draw()?;
            for (k, t) in d.ground_truth.iter().enumerate() {
                let s = chart.draw_series(DashedLineSeries::new(
                    finite_path(t),
                    6,
                    4,
                    BLACK.stroke_width(2),
                ))?;
                if k == 0 {
                    s.label("ground truth").legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2))
                    });
                }
            }
            for (k, t) in generated.iter().enumerate() {
                let s = chart.draw_series(LineSeries::new(
                    finite_path(t),
                    RGBColor(214, 39, 40).stroke_width(2),
                ))?;
                if k == 0 {
                    s.label("generated (modulated DMP)").legend(|(x, y)| {
                        PathElement::new(
                            vec![(x, y), (x + 20, y)],
                            RGBColor(214, 39, 40).stroke_width(2),
                        )
                    });
                }
            }
            if !d.ground_truth.is_empty() || !generated.is_empty() {
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::UpperLeft)
                    .background_style(WHITE.mix(0.85))
                    .border_style(RGBColor(160, 160, 160))
                    .label_font(font(13))
                    .draw()?;
            }
        }
        Ok(())
    }
}

/// Joint-angle panels (one per joint).
pub(crate) struct Fig2JointsPlot<'a> {
    data: &'a Fig2,
    n_joints: usize,
}

/// Builds the joint-angle figure (`None` when no joint angles were recorded).
pub(crate) fn build_joints(r: &ReproduceResults) -> Option<Fig2JointsPlot<'_>> {
    let d = &r.fig2;
    let n_joints = d
        .joint_angles
        .iter()
        .flat_map(|(_, ms)| ms.iter().flat_map(|m| m.iter().map(Vec::len)))
        .max()
        .unwrap_or(0);
    (n_joints > 0).then_some(Fig2JointsPlot { data: d, n_joints })
}

fn source_color(name: &str, i: usize) -> RGBColor {
    let l = name.to_lowercase();
    if l.contains("truth") {
        BLACK
    } else if l.contains("ss") {
        RGBColor(31, 90, 220)
    } else if l.contains("joint") {
        RGBColor(214, 39, 40)
    } else {
        series_color(i)
    }
}

impl Plot for Fig2JointsPlot<'_> {
    fn size(&self) -> (u32, u32) {
        let cols = self.n_joints.min(4) as u32;
        let rows = (self.n_joints as u32 + 1).div_ceil(cols.max(1));
        (300 * cols.max(1), 60 + 250 * rows)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let cols = self.n_joints.clamp(1, 4);
        let rows = (self.n_joints + 1).div_ceil(cols);
        let root = root.titled("Joint angles of the interpolated movements", font(20))?;
        let areas = root.split_evenly((rows, cols));
        for (j, area) in areas.iter().enumerate().take(self.n_joints) {
            let mut ext = Extent::default();
            let mut t_max = 1.0f64;
            for (_, ms) in &self.data.joint_angles {
                for m in ms {
                    t_max = t_max.max(m.len() as f64 - 1.0);
                    for (t, q) in m.iter().enumerate() {
                        if let Some(&v) = q.get(j) {
                            ext.add(t as f64, v);
                        }
                    }
                }
            }
            let (_, yr) = ext.ranges(0.08);
            let mut chart = ChartBuilder::on(area)
                .caption(format!("joint {}", j + 1), font(15))
                .margin(8)
                .x_label_area_size(30)
                .y_label_area_size(48)
                .build_cartesian_2d(0.0..t_max, yr)?;
            chart
                .configure_mesh()
                .x_labels(5)
                .y_labels(5)
                .label_style(font(12))
                .light_line_style(RGBColor(240, 240, 240))
                .draw()?;
            for (si, (name, ms)) in self.data.joint_angles.iter().enumerate() {
                let c = source_color(name, si);
                for m in ms {
                    let pts: Vec<(f64, f64)> = m
                        .iter()
                        .enumerate()
                        .filter_map(|(t, q)| q.get(j).map(|&v| (t as f64, v)))
                        .filter(|(_, v)| v.is_finite())
                        .collect();
                    chart.draw_series(LineSeries::new(pts, c.stroke_width(1)))?;
                }
            }
        }
        // Legend in the first free cell.
        if let Some(area) = areas.get(self.n_joints) {
            for (si, (name, _)) in self.data.joint_angles.iter().enumerate() {
                let y = 40 + 28 * si as i32;
                let c = source_color(name, si);
                area.draw(&PathElement::new(vec![(30, y), (70, y)], c.stroke_width(3)))?;
                area.draw(&Text::new(name.clone(), (80, y - 8), font(15)))?;
            }
            area.draw(&Text::new(
                "x axis: sample index",
                (30, 50 + 28 * self.data.joint_angles.len() as i32),
                font(13),
            ))?;
        }
        Ok(())
    }
}

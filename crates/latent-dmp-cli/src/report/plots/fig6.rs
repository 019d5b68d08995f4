//! Fig. 6: heat map of the success ratio of interpolated arm movements. Rows: method × init
//! (joint space first), columns: interpolation widths, colour: ratio (viridis, 0 → 1), the
//! ratio printed in each cell; last column: one-sided paired t-test p-value against joint
//! space (bold when below 0.05).

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use latent_dmp::experiments::results::ReproduceResults;

use super::{DrawResult, Plot, font};
use crate::report::names::{fixed, ordered_rows, row_label};

/// Heat-map data: rows, widths, `cells[row][col]`, p-values per row.
pub(crate) struct Fig6Plot {
    pub(crate) title: String,
    pub(crate) rows: Vec<String>,
    pub(crate) widths: Vec<String>,
    pub(crate) cells: Vec<Vec<Option<f64>>>,
    pub(crate) pvalues: Option<Vec<Option<f64>>>,
    /// Index of the first row of each method group (for separators).
    pub(crate) group_starts: Vec<usize>,
}

const LEFT: i32 = 200;
const TOP: i32 = 96;
const CELL_W: i32 = 60;
const CELL_H: i32 = 26;
const P_W: i32 = 78;

/// Builds Fig. 6 from the results (`None` when the arm experiment was not run).
pub(crate) fn build(r: &ReproduceResults) -> Option<Fig6Plot> {
    if r.fig6.is_empty() {
        return None;
    }
    let rows = ordered_rows(r.fig6.iter().map(|e| (e.method.name(), e.init.name())));
    let mut widths: Vec<usize> = r.fig6.iter().map(|e| e.width).collect();
    widths.sort_unstable();
    widths.dedup();
    let cells = rows
        .iter()
        .map(|(m, i)| {
            widths
                .iter()
                .map(|w| {
                    r.fig6
                        .iter()
                        .find(|e| e.method.name() == *m && e.init.name() == *i && e.width == *w)
                        .map(|e| e.success_ratio)
                })
                .collect()
        })
        .collect();
    let pvalues = (!r.fig6_pvalues.is_empty()).then(|| {
        rows.iter()
            .map(|(m, i)| {
                r.fig6_pvalues
                    .iter()
                    .find(|p| p.method.name() == *m && p.init.name() == *i)
                    .map(|p| p.p_value)
            })
            .collect()
    });
    let group_starts = (0..rows.len())
        .filter(|&k| k == 0 || rows[k].0 != rows[k - 1].0)
        .collect();
    Some(Fig6Plot {
        title: "Success ratio of interpolated arm movements (Fig. 6)".into(),
        rows: rows.iter().map(|(m, i)| row_label(m, i)).collect(),
        widths: widths.iter().map(|w| w.to_string()).collect(),
        cells,
        pvalues,
        group_starts,
    })
}

/// Viridis colour of a ratio in [0, 1].
fn ratio_color(v: f64) -> RGBColor {
    ViridisRGB::get_color(v.clamp(0.0, 1.0) as f32)
}

impl Plot for Fig6Plot {
    fn size(&self) -> (u32, u32) {
        let w = LEFT + CELL_W * self.widths.len() as i32 + P_W + 110;
        let h = TOP + CELL_H * self.rows.len() as i32 + 60;
        (w.max(560) as u32, h as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let centre = Pos::new(HPos::Center, VPos::Center);
        let right = Pos::new(HPos::Right, VPos::Center);
        root.draw(&Text::new(self.title.clone(), (16, 14), font(20)))?;
        let nw = self.widths.len() as i32;
        // Column headers.
        root.draw(&Text::new(
            "interpolation width",
            (LEFT + CELL_W * nw / 2, TOP - 40),
            font(15).pos(centre),
        ))?;
        for (j, w) in self.widths.iter().enumerate() {
            let x = LEFT + CELL_W * j as i32 + CELL_W / 2;
            root.draw(&Text::new(w.clone(), (x, TOP - 14), font(15).pos(centre)))?;
        }
        let px = LEFT + CELL_W * nw + 10;
        if self.pvalues.is_some() {
            root.draw(&Text::new(
                "p-value",
                (px + P_W / 2, TOP - 14),
                font(15).pos(centre),
            ))?;
        }
        for (k, label) in self.rows.iter().enumerate() {
            let y = TOP + CELL_H * k as i32;
            root.draw(&Text::new(
                label.clone(),
                (LEFT - 8, y + CELL_H / 2),
                font(14).pos(right),
            ))?;
            for (j, v) in self.cells[k].iter().enumerate() {
                let x = LEFT + CELL_W * j as i32;
                let rect = [(x, y), (x + CELL_W, y + CELL_H)];
                match v.filter(|v| v.is_finite()) {
                    Some(v) => {
                        root.draw(&Rectangle::new(rect, ratio_color(v).filled()))?;
                        let fg = if v < 0.6 { WHITE } else { BLACK };
                        root.draw(&Text::new(
                            fixed(v, 2),
                            (x + CELL_W / 2, y + CELL_H / 2),
                            font(13).color(&fg).pos(centre),
                        ))?;
                    }
                    None => {
                        root.draw(&Rectangle::new(rect, RGBColor(225, 225, 225).filled()))?;
                        let text = if v.is_some() { "n/a" } else { "–" };
                        root.draw(&Text::new(
                            text,
                            (x + CELL_W / 2, y + CELL_H / 2),
                            font(13).color(&RGBColor(90, 90, 90)).pos(centre),
                        ))?;
                    }
                }
                root.draw(&Rectangle::new(rect, WHITE.stroke_width(1)))?;
            }
            if let Some(p) = self.pvalues.as_ref().and_then(|ps| ps[k]) {
                let style = if p.is_finite() && p < 0.05 {
                    ("sans-serif", 13, FontStyle::Bold).into_font().into()
                } else {
                    font(13)
                };
                let text = if p.is_finite() && p < 1e-3 {
                    format!("{p:.1e}")
                } else {
                    fixed(p, 3)
                };
                root.draw(&Text::new(
                    text,
                    (px + P_W / 2, y + CELL_H / 2),
                    style.pos(centre),
                ))?;
            }
        }
        // Group separators.
        let x_end = LEFT + CELL_W * nw + if self.pvalues.is_some() { P_W + 10 } else { 0 };
        for &g in &self.group_starts {
            if g > 0 {
                let y = TOP + CELL_H * g as i32;
                root.draw(&PathElement::new(
                    vec![(10, y), (x_end, y)],
                    BLACK.stroke_width(2),
                ))?;
            }
        }
        // Colour bar.
        let cx = x_end + 28;
        let bar_h = (CELL_H * self.rows.len() as i32).clamp(120, 300);
        for s in 0..bar_h {
            let v = 1.0 - f64::from(s) / f64::from(bar_h - 1);
            root.draw(&Rectangle::new(
                [(cx, TOP + s), (cx + 18, TOP + s + 1)],
                ratio_color(v).filled(),
            ))?;
        }
        root.draw(&Rectangle::new(
            [(cx, TOP), (cx + 18, TOP + bar_h)],
            BLACK.stroke_width(1),
        ))?;
        for (v, label) in [(1.0, "1"), (0.5, "0.5"), (0.0, "0")] {
            let y = TOP + ((1.0 - v) * f64::from(bar_h - 1)) as i32;
            root.draw(&Text::new(
                label,
                (cx + 24, y),
                font(13).pos(Pos::new(HPos::Left, VPos::Center)),
            ))?;
        }
        root.draw(&Text::new(
            "ratio",
            (cx - 4, TOP - 14),
            font(14).pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
        Ok(())
    }
}

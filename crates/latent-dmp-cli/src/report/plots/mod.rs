//! The report's figures, drawn with plotters to SVG (no fonts needed by viewers) and PNG
//! (text rasterised with the bundled DejaVu Sans, registered from bytes).
//!
//! One file per figure; each exposes `build(&ReproduceResults) -> Option<impl Plot>`, `None`
//! when the run has no data for it. Non-finite values are skipped when drawing (they are
//! reported as `n/a` in the tables and listed in the report's data checks).

pub(crate) mod coupling;
pub(crate) mod dmp_sensitivity;
pub(crate) mod fig2;
pub(crate) mod fig5;
pub(crate) mod fig6;
pub(crate) mod fig6_margins;
pub(crate) mod fig7;
pub(crate) mod fig8;
pub(crate) mod fig9a;
pub(crate) mod fig9b;
pub(crate) mod ground_truth;
pub(crate) mod policy_improvement;
pub(crate) mod table2;

use std::ops::Range;
use std::sync::OnceLock;

use anyhow::{Context, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

/// DejaVu Sans (Bitstream Vera licence, see `assets/DejaVuSans-LICENSE.txt`).
static FONT_BYTES: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");

/// Registers the bundled font as plotters' `sans-serif` (once per process).
fn ensure_font() -> anyhow::Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(anyhow!("the bundled DejaVu Sans font could not be parsed"))
    }
}

/// Result of drawing onto a backend.
pub(crate) type DrawResult<DB> =
    Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// A figure that can be drawn onto any plotters backend.
pub(crate) trait Plot {
    /// Size in pixels (SVG user units).
    fn size(&self) -> (u32, u32);
    /// Draws the figure onto a white root area.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB>;
}

/// Renders a figure to SVG text.
pub(crate) fn to_svg<P: Plot>(p: &P) -> anyhow::Result<String> {
    ensure_font()?;
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, p.size()).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        p.draw(&root).map_err(|e| anyhow!("drawing SVG: {e}"))?;
        root.present().map_err(|e| anyhow!("{e}"))?;
    }
    Ok(s)
}

/// Renders a figure to PNG bytes (RGB, 8 bit).
pub(crate) fn to_png<P: Plot>(p: &P) -> anyhow::Result<Vec<u8>> {
    ensure_font()?;
    let (w, h) = p.size();
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        p.draw(&root).map_err(|e| anyhow!("drawing PNG: {e}"))?;
        root.present().map_err(|e| anyhow!("{e}"))?;
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().context("PNG header")?;
        writer.write_image_data(&buf).context("PNG data")?;
        writer.finish().context("PNG end")?;
    }
    Ok(out)
}

/// The report's font at `size` pixels.
pub(crate) fn font(size: u32) -> TextStyle<'static> {
    ("sans-serif", size).into_font().into()
}

/// Green, blue, red for the high, low and very low punch (the paper's Fig. 7 colours);
/// other labels by index.
pub(crate) fn punch_color(label: &str, index: usize) -> RGBColor {
    let l = label.to_lowercase();
    if l.contains("very") {
        RGBColor(214, 39, 40)
    } else if l.contains("low") {
        RGBColor(31, 90, 220)
    } else if l.contains("high") {
        RGBColor(30, 150, 50)
    } else {
        [
            RGBColor(30, 150, 50),
            RGBColor(31, 90, 220),
            RGBColor(214, 39, 40),
        ]
        .get(index)
        .copied()
        .unwrap_or_else(|| series_color(index))
    }
}

/// A fixed colour per method name, shared by all figures (joint space black, SS-GPLVM red).
pub(crate) fn method_color(name: &str, fallback: usize) -> RGBColor {
    match name {
        "joint" => RGBColor(20, 20, 20),
        "pca" => RGBColor(255, 127, 14),
        "gtm" => RGBColor(188, 189, 34),
        "ukr" => RGBColor(140, 86, 75),
        "gplvm" => RGBColor(31, 119, 180),
        "gplvm-back" => RGBColor(148, 103, 189),
        "gpdm" => RGBColor(23, 170, 190),
        "ss-gplvm" => RGBColor(214, 39, 40),
        _ => series_color(fallback),
    }
}

/// Draws a legend of coloured line samples and labels, top-down from `(x, y)`.
pub(crate) fn side_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    entries: &[(String, RGBColor)],
) -> DrawResult<DB> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    for (k, (label, c)) in entries.iter().enumerate() {
        let yy = y + 24 * k as i32;
        area.draw(&PathElement::new(
            vec![(x, yy), (x + 26, yy)],
            c.stroke_width(3),
        ))?;
        area.draw(&Text::new(
            label.clone(),
            (x + 34, yy),
            font(14).pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
    }
    Ok(())
}

/// A qualitative palette (Tableau 10).
pub(crate) fn series_color(i: usize) -> RGBColor {
    const P: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    P[i % P.len()]
}

/// Whether both coordinates are finite.
pub(crate) fn finite2(p: &[f64; 2]) -> bool {
    p[0].is_finite() && p[1].is_finite()
}

/// Bounding box of finite points, grown by [`Extent::add`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Extent {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Default for Extent {
    fn default() -> Self {
        Extent {
            x0: f64::INFINITY,
            x1: f64::NEG_INFINITY,
            y0: f64::INFINITY,
            y1: f64::NEG_INFINITY,
        }
    }
}

impl Extent {
    /// Includes a point (ignored when not finite).
    pub(crate) fn add(&mut self, x: f64, y: f64) {
        if x.is_finite() && y.is_finite() {
            self.x0 = self.x0.min(x);
            self.x1 = self.x1.max(x);
            self.y0 = self.y0.min(y);
            self.y1 = self.y1.max(y);
        }
    }

    /// Includes all points.
    pub(crate) fn add_all<'a>(&mut self, pts: impl IntoIterator<Item = &'a [f64; 2]>) {
        for p in pts {
            self.add(p[0], p[1]);
        }
    }

    /// Padded ranges (a fraction `pad` of the span each side; unit ranges when empty).
    pub(crate) fn ranges(&self, pad: f64) -> (Range<f64>, Range<f64>) {
        (padded(self.x0, self.x1, pad), padded(self.y0, self.y1, pad))
    }

    /// Ranges with equal scale on both axes for a plot area of `w × h` pixels.
    pub(crate) fn equal_ranges(&self, pad: f64, w: f64, h: f64) -> (Range<f64>, Range<f64>) {
        let (xr, yr) = self.ranges(pad);
        let (sx, sy) = (xr.end - xr.start, yr.end - yr.start);
        let per_px = (sx / w).max(sy / h);
        let (cx, cy) = ((xr.start + xr.end) / 2.0, (yr.start + yr.end) / 2.0);
        let (hx, hy) = (per_px * w / 2.0, per_px * h / 2.0);
        (cx - hx..cx + hx, cy - hy..cy + hy)
    }
}

fn padded(lo: f64, hi: f64, pad: f64) -> Range<f64> {
    if !(lo.is_finite() && hi.is_finite()) || lo > hi {
        return 0.0..1.0;
    }
    let span = hi - lo;
    if span <= 1e-12 * lo.abs().max(1.0) {
        let d = 0.5 * lo.abs().max(1.0);
        return lo - d..hi + d;
    }
    lo - pad * span..hi + pad * span
}

/// Log-axis range of the positive finite values (a decade around 1 when there are none).
pub(crate) fn log_range(values: impl IntoIterator<Item = f64>) -> Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        if v.is_finite() && v > 0.0 {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return 0.1..10.0;
    }
    let (l, h) = (lo.log10().floor(), hi.log10().ceil());
    let h = if h <= l { l + 1.0 } else { h };
    10f64.powf(l)..10f64.powf(h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extent_ignores_non_finite_and_pads() {
        let mut e = Extent::default();
        e.add(f64::NAN, 1.0);
        e.add(0.0, 0.0);
        e.add(2.0, 1.0);
        let (x, y) = e.ranges(0.1);
        assert!((x.start + 0.2).abs() < 1e-12 && (x.end - 2.2).abs() < 1e-12);
        assert!((y.start + 0.1).abs() < 1e-12 && (y.end - 1.1).abs() < 1e-12);
        let (x, y) = Extent::default().ranges(0.1);
        assert_eq!((x, y), (0.0..1.0, 0.0..1.0));
    }

    #[test]
    fn equal_ranges_have_equal_units_per_pixel() {
        let mut e = Extent::default();
        e.add(0.0, 0.0);
        e.add(4.0, 1.0);
        let (x, y) = e.equal_ranges(0.0, 400.0, 200.0);
        let ux = (x.end - x.start) / 400.0;
        let uy = (y.end - y.start) / 200.0;
        assert!((ux - uy).abs() < 1e-12);
        assert!(x.start <= 0.0 && x.end >= 4.0 && y.start <= 0.0 && y.end >= 1.0);
    }

    #[test]
    fn log_range_covers_decades() {
        let r = log_range([0.02, 3.0, f64::NAN, -1.0, 0.0]);
        assert!((r.start - 0.01).abs() < 1e-15 && (r.end - 10.0).abs() < 1e-12);
        assert_eq!(log_range([f64::NAN]), 0.1..10.0);
    }
}

//! Renders a [`Document`] to a self-contained HTML page (`index.html`).
//!
//! The page has inline CSS, every figure's SVG inlined (the `xmlns` attribute is dropped, as
//! HTML5 does not need it for inline SVG), and no reference to any external resource, so it
//! opens offline and can be mailed as one file.

use super::FigureFiles;
use super::document::{Align, Block, Document, Inline, Rich, Table};

const CSS: &str = r#"
:root { color-scheme: light; --fg: #1d1f21; --muted: #5a5f66; --rule: #d8dbe0; --accent: #2b5797; }
* { box-sizing: border-box; }
body { margin: 0; color: var(--fg); background: #fff;
  font: 16px/1.55 -apple-system, "Segoe UI", "DejaVu Sans", "Helvetica Neue", Arial, sans-serif; }
main { max-width: 68rem; margin: 0 auto; padding: 2rem 1.5rem 4rem; }
h1 { font-size: 1.9rem; line-height: 1.25; margin: 0 0 1rem; }
h2 { font-size: 1.4rem; margin: 2.5rem 0 0.8rem; padding-bottom: 0.25rem; border-bottom: 1px solid var(--rule); }
h3 { font-size: 1.12rem; margin: 1.8rem 0 0.6rem; }
p, ul { margin: 0.6rem 0; }
nav { font-size: 0.92rem; background: #f6f8fa; border: 1px solid var(--rule); border-radius: 6px; padding: 0.6rem 1rem; }
nav ol { margin: 0.3rem 0; padding-left: 1.3rem; columns: 2; }
a { color: var(--accent); }
code { font-family: "DejaVu Sans Mono", Menlo, Consolas, monospace; font-size: 0.9em; background: #f2f4f7; padding: 0 0.25em; border-radius: 3px; }
.note { border-left: 4px solid #e0a100; background: #fff8e6; padding: 0.5rem 0.9rem; margin: 0.8rem 0; }
.table-wrap { overflow-x: auto; margin: 0.6rem 0 1.2rem; }
.caption { color: var(--muted); font-size: 0.95rem; margin-bottom: 0.3rem; }
table { border-collapse: collapse; font-size: 0.9rem; font-variant-numeric: tabular-nums; }
th, td { padding: 0.3rem 0.6rem; border-bottom: 1px solid var(--rule); vertical-align: top; }
th { background: #eef1f5; text-align: left; border-bottom: 2px solid #b9bfc8; white-space: nowrap; }
tbody tr:nth-child(even) { background: #fafbfc; }
tbody tr:hover { background: #eef4ff; }
td.r, th.r { text-align: right; white-space: nowrap; }
figure { margin: 1.2rem 0 2rem; }
figure svg { display: block; max-width: 100%; height: auto; margin: 0 auto; border: 1px solid #eceef1; }
figcaption { color: var(--muted); font-size: 0.95rem; margin-top: 0.5rem; }
footer { margin-top: 3rem; color: var(--muted); font-size: 0.9rem; }
"#;

/// Escapes text for HTML element content and attribute values.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// Inline text to HTML.
pub fn inline(r: &Rich) -> String {
    let mut s = String::new();
    for i in &r.0 {
        match i {
            Inline::Text(t) => s.push_str(&escape(t)),
            Inline::Sub(t) => s.push_str(&format!("<sub>{}</sub>", escape(t))),
            Inline::Sup(t) => s.push_str(&format!("<sup>{}</sup>", escape(t))),
            Inline::Strong(t) => s.push_str(&format!("<strong>{}</strong>", escape(t))),
            Inline::Code(t) => s.push_str(&format!("<code>{}</code>", escape(t))),
        }
    }
    s
}

fn table(t: &Table) -> String {
    let class = |j: usize| match t.align.get(j) {
        Some(Align::Right) => " class=\"r\"",
        _ => "",
    };
    let mut s = String::from("<div class=\"table-wrap\"><table>\n<thead><tr>");
    for (j, h) in t.header.iter().enumerate() {
        s.push_str(&format!("<th{}>{}</th>", class(j), inline(h)));
    }
    s.push_str("</tr></thead>\n<tbody>\n");
    for row in &t.rows {
        s.push_str("<tr>");
        for (j, c) in row.iter().enumerate() {
            s.push_str(&format!("<td{}>{}</td>", class(j), inline(c)));
        }
        s.push_str("</tr>\n");
    }
    s.push_str("</tbody></table></div>\n");
    s
}

/// Prepares a standalone SVG document for inlining: drops an XML declaration and the
/// namespace attribute.
pub fn inline_svg(svg: &str) -> String {
    let body = match svg.find("<svg") {
        Some(i) => &svg[i..],
        None => svg,
    };
    body.replacen(" xmlns=\"http://www.w3.org/2000/svg\"", "", 1)
        .replacen("xmlns=\"http://www.w3.org/2000/svg\"", "", 1)
}

/// Renders the document; `figures` supplies the SVG text of each rendered figure.
pub fn render(doc: &Document, figures: &[FigureFiles]) -> String {
    let mut body = String::new();
    let mut toc = String::new();
    for b in &doc.blocks {
        match b {
            Block::Heading { level, text, id } => {
                let l = (*level).clamp(2, 4);
                body.push_str(&format!(
                    "<h{l} id=\"{}\">{}</h{l}>\n",
                    escape(id),
                    inline(text)
                ));
                if l == 2 {
                    toc.push_str(&format!(
                        "<li><a href=\"#{}\">{}</a></li>",
                        escape(id),
                        inline(text)
                    ));
                }
            }
            Block::Paragraph(r) => body.push_str(&format!("<p>{}</p>\n", inline(r))),
            Block::Note(r) => body.push_str(&format!("<p class=\"note\">{}</p>\n", inline(r))),
            Block::List(items) => {
                body.push_str("<ul>\n");
                for it in items {
                    body.push_str(&format!("<li>{}</li>\n", inline(it)));
                }
                body.push_str("</ul>\n");
            }
            Block::Table { caption, table: t } => {
                if let Some(c) = caption {
                    body.push_str(&format!("<p class=\"caption\">{}</p>\n", inline(c)));
                }
                body.push_str(&table(t));
            }
            Block::Figure { stem, caption } => match figures.iter().find(|f| &f.stem == stem) {
                Some(f) => body.push_str(&format!(
                    "<figure id=\"{}\" role=\"img\" aria-label=\"{}\">\n{}\n<figcaption>{}</figcaption>\n</figure>\n",
                    escape(stem),
                    escape(&caption.plain()),
                    inline_svg(&f.svg_text),
                    inline(caption)
                )),
                None => body.push_str(&format!(
                    "<p class=\"note\">Figure <code>{}</code> not rendered (no data in this run).</p>\n",
                    escape(stem)
                )),
            },
        }
    }
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{title}</title>\n<style>{CSS}</style>\n</head>\n<body>\n<main>\n\
         <h1>{title}</h1>\n<nav><strong>Contents</strong><ol>{toc}</ol></nav>\n{body}\
         <footer>Generated by latent-dmp from results.json.</footer>\n</main>\n</body>\n</html>\n",
        title = escape(&doc.title),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svg_is_inlined_without_namespace_url() {
        let s = inline_svg(
            "<?xml version=\"1.0\"?>\n<svg width=\"1\" xmlns=\"http://www.w3.org/2000/svg\"></svg>",
        );
        assert_eq!(s, "<svg width=\"1\"></svg>");
    }

    #[test]
    fn text_is_escaped() {
        assert_eq!(
            escape("<a href=\"x\">&'"),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;"
        );
    }
}

//! Renders a [`Document`] to GitHub-flavoured Markdown (`report.md`).
//!
//! Subscripts and superscripts use inline `<sub>`/`<sup>` HTML (rendered by GitHub and most
//! viewers); figures link `figures/<stem>.svg` with the PNG beside it.

use super::FigureFiles;
use super::document::{Align, Block, Document, Inline, Rich, Table};

/// Escapes Markdown metacharacters in literal text (and `|` for table cells).
fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '\\' | '*' | '`' | '[' | ']' | '|' | '#' => {
                out.push('\\');
                out.push(c);
            }
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '\n' => out.push(' '),
            _ => out.push(c),
        }
    }
    out
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Inline text to Markdown.
pub fn inline(r: &Rich) -> String {
    let mut s = String::new();
    for i in &r.0 {
        match i {
            Inline::Text(t) => s.push_str(&escape(t)),
            Inline::Sub(t) => s.push_str(&format!("<sub>{}</sub>", html_escape(t))),
            Inline::Sup(t) => s.push_str(&format!("<sup>{}</sup>", html_escape(t))),
            Inline::Strong(t) => s.push_str(&format!("**{}**", escape(t))),
            Inline::Code(t) => s.push_str(&format!("`{}`", t.replace('`', "'"))),
        }
    }
    s
}

fn table(t: &Table) -> String {
    let ncol = t
        .rows
        .iter()
        .map(Vec::len)
        .chain(std::iter::once(t.header.len()))
        .max()
        .unwrap_or(0);
    let cell = |row: &[Rich], j: usize| row.get(j).map(inline).unwrap_or_default();
    let mut s = String::new();
    s.push('|');
    for j in 0..ncol {
        s.push_str(&format!(" {} |", cell(&t.header, j)));
    }
    s.push_str("\n|");
    for j in 0..ncol {
        s.push_str(match t.align.get(j) {
            Some(Align::Right) => "---:|",
            _ => "---|",
        });
    }
    s.push('\n');
    for row in &t.rows {
        s.push('|');
        for j in 0..ncol {
            s.push_str(&format!(" {} |", cell(row, j)));
        }
        s.push('\n');
    }
    s
}

/// Short alternative text of a figure: its caption's bold lead (`Fig. 6.`), else the stem.
fn alt_text(caption: &Rich, stem: &str) -> String {
    caption
        .0
        .iter()
        .find_map(|i| match i {
            Inline::Strong(t) => Some(t.trim_end_matches('.').to_string()),
            _ => None,
        })
        .unwrap_or_else(|| format!("figure {stem}"))
}

/// Renders the document; `figures` tells which figures exist and their file names.
pub fn render(doc: &Document, figures: &[FigureFiles]) -> String {
    let mut s = format!("# {}\n\n", escape(&doc.title));
    for b in &doc.blocks {
        match b {
            Block::Heading { level, text, .. } => {
                let hashes = "#".repeat(usize::from((*level).clamp(1, 6)));
                s.push_str(&format!("{hashes} {}\n\n", inline(text)));
            }
            Block::Paragraph(r) => s.push_str(&format!("{}\n\n", inline(r))),
            Block::Note(r) => s.push_str(&format!("> {}\n\n", inline(r))),
            Block::List(items) => {
                for it in items {
                    s.push_str(&format!("- {}\n", inline(it)));
                }
                s.push('\n');
            }
            Block::Table { caption, table: t } => {
                if let Some(c) = caption {
                    s.push_str(&format!("{}\n\n", inline(c)));
                }
                s.push_str(&table(t));
                s.push('\n');
            }
            Block::Figure { stem, caption } => match figures.iter().find(|f| &f.stem == stem) {
                Some(f) => {
                    let alt = escape(&alt_text(caption, stem));
                    let png = f
                        .png
                        .as_ref()
                        .map(|p| format!(" ([PNG](figures/{p}))"))
                        .unwrap_or_default();
                    s.push_str(&format!(
                        "![{alt}](figures/{})\n\n{}{png}\n\n",
                        f.svg,
                        inline(caption)
                    ));
                }
                None => s.push_str(&format!(
                    "> Figure `{stem}` not rendered (no data in this run).\n\n"
                )),
            },
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::document::rich;

    #[test]
    fn escapes_table_pipes_and_keeps_subscripts() {
        let s = inline(&rich("a|b e_{m}^{JS} <x> *y*"));
        assert_eq!(s, "a\\|b e<sub>m</sub><sup>JS</sup> &lt;x&gt; \\*y\\*");
    }

    #[test]
    fn table_has_alignment_row() {
        let t = Table {
            header: vec![rich("a"), rich("b")],
            align: vec![Align::Left, Align::Right],
            rows: vec![vec![rich("x"), rich("1")]],
        };
        assert_eq!(table(&t), "| a | b |\n|---|---:|\n| x | 1 |\n");
    }
}

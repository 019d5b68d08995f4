//! A small document model rendered both to Markdown ([`super::markdown`]) and to HTML
//! ([`super::html`]), so the two reports carry the same content.
//!
//! Inline text is written with a tiny markup parsed by [`rich`]: `_{m}` is a subscript,
//! `^{JS}` a superscript, `**bold**` strong text and `` `code` `` code; everything else is
//! literal text (escaped by each renderer).

/// One piece of inline text.
#[derive(Debug, Clone, PartialEq)]
pub enum Inline {
    /// Literal text.
    Text(String),
    /// Subscript.
    Sub(String),
    /// Superscript.
    Sup(String),
    /// Strong emphasis.
    Strong(String),
    /// Code.
    Code(String),
}

/// A run of inline text.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Rich(pub Vec<Inline>);

impl Rich {
    /// The text without markup (for `alt` attributes and plot labels).
    pub fn plain(&self) -> String {
        let mut s = String::new();
        for i in &self.0 {
            match i {
                Inline::Text(t) | Inline::Strong(t) | Inline::Code(t) => s.push_str(t),
                Inline::Sub(t) => {
                    s.push('_');
                    s.push_str(t);
                }
                Inline::Sup(t) => {
                    s.push('^');
                    s.push_str(t);
                }
            }
        }
        s
    }

    /// Appends another run.
    pub fn push(mut self, other: Rich) -> Rich {
        self.0.extend(other.0);
        self
    }
}

impl From<&str> for Rich {
    fn from(s: &str) -> Self {
        rich(s)
    }
}

impl From<String> for Rich {
    fn from(s: String) -> Self {
        rich(&s)
    }
}

/// Literal text, no markup parsing (for data such as notes and finding details).
pub fn lit(s: impl Into<String>) -> Rich {
    Rich(vec![Inline::Text(s.into())])
}

/// Parses the inline markup described in the module docs.
pub fn rich(s: &str) -> Rich {
    let mut out = Vec::new();
    let mut text = String::new();
    let chars: Vec<char> = s.chars().collect();
    let mut i = 0;
    let flush = |text: &mut String, out: &mut Vec<Inline>| {
        if !text.is_empty() {
            out.push(Inline::Text(std::mem::take(text)));
        }
    };
    while i < chars.len() {
        let c = chars[i];
        let next = chars.get(i + 1).copied();
        let closing = |from: usize, pat: &[char]| -> Option<usize> {
            (from..chars.len()).find(|&j| chars[j..].starts_with(pat))
        };
        match (c, next) {
            ('_', Some('{')) | ('^', Some('{')) => {
                if let Some(end) = closing(i + 2, &['}']) {
                    flush(&mut text, &mut out);
                    let inner: String = chars[i + 2..end].iter().collect();
                    out.push(if c == '_' {
                        Inline::Sub(inner)
                    } else {
                        Inline::Sup(inner)
                    });
                    i = end + 1;
                    continue;
                }
            }
            ('*', Some('*')) => {
                if let Some(end) = closing(i + 2, &['*', '*']) {
                    flush(&mut text, &mut out);
                    out.push(Inline::Strong(chars[i + 2..end].iter().collect()));
                    i = end + 2;
                    continue;
                }
            }
            ('`', _) => {
                if let Some(end) = closing(i + 1, &['`']) {
                    flush(&mut text, &mut out);
                    out.push(Inline::Code(chars[i + 1..end].iter().collect()));
                    i = end + 1;
                    continue;
                }
            }
            _ => {}
        }
        text.push(c);
        i += 1;
    }
    flush(&mut text, &mut out);
    Rich(out)
}

/// Column alignment of a table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    /// Left-aligned (text).
    Left,
    /// Right-aligned (numbers).
    Right,
}

/// A table with a header row.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// Header cells.
    pub header: Vec<Rich>,
    /// Alignment per column (missing columns are left-aligned).
    pub align: Vec<Align>,
    /// Body rows.
    pub rows: Vec<Vec<Rich>>,
}

/// A block of the document.
#[derive(Debug, Clone, PartialEq)]
pub enum Block {
    /// Section heading; `id` is the HTML anchor.
    Heading {
        /// 1 (title) to 3.
        level: u8,
        /// Heading text.
        text: Rich,
        /// Anchor.
        id: String,
    },
    /// A paragraph.
    Paragraph(Rich),
    /// A note shown as an aside ("not run", warnings).
    Note(Rich),
    /// A bulleted list.
    List(Vec<Rich>),
    /// A table, with an optional caption above it.
    Table {
        /// Caption.
        caption: Option<Rich>,
        /// The table.
        table: Table,
    },
    /// A figure, referring to a rendered figure by file stem.
    Figure {
        /// File stem under `figures/` (`fig6` → `figures/fig6.svg`).
        stem: String,
        /// Caption.
        caption: Rich,
    },
}

/// The whole document: a title and blocks.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Document {
    /// Document title.
    pub title: String,
    /// Content.
    pub blocks: Vec<Block>,
}

impl Document {
    /// Appends a heading.
    pub fn heading(&mut self, level: u8, text: &str, id: &str) {
        self.blocks.push(Block::Heading {
            level,
            text: rich(text),
            id: id.into(),
        });
    }

    /// Appends a paragraph.
    pub fn para(&mut self, text: impl Into<Rich>) {
        self.blocks.push(Block::Paragraph(text.into()));
    }

    /// Appends a note.
    pub fn note(&mut self, text: impl Into<Rich>) {
        self.blocks.push(Block::Note(text.into()));
    }

    /// Appends a table.
    pub fn table(&mut self, caption: Option<Rich>, table: Table) {
        self.blocks.push(Block::Table { caption, table });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markup_is_parsed() {
        let r = rich("e_{m}^{JS} = **0.75** in `x_y`, a_b and 2^3");
        assert_eq!(
            r.0,
            vec![
                Inline::Text("e".into()),
                Inline::Sub("m".into()),
                Inline::Sup("JS".into()),
                Inline::Text(" = ".into()),
                Inline::Strong("0.75".into()),
                Inline::Text(" in ".into()),
                Inline::Code("x_y".into()),
                Inline::Text(", a_b and 2^3".into()),
            ]
        );
        assert_eq!(r.plain(), "e_m^JS = 0.75 in x_y, a_b and 2^3");
    }

    #[test]
    fn unclosed_markup_stays_text() {
        assert_eq!(
            rich("a_{b and **c").0,
            vec![Inline::Text("a_{b and **c".into())]
        );
    }
}

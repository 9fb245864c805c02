//! Self-contained HTML reports (`index.html` of `spacearm reproduce`, and
//! the reports of later analyses): a page of sections, each a list of
//! blocks (paragraphs, tables, figures with captions).

pub mod alternate;
pub mod chapter3;
pub mod chapter4;
pub mod diagnose;
pub mod sweep;

use std::fmt::Write as _;

/// A block of content.
#[derive(Debug, Clone)]
pub enum Block {
    /// A paragraph (plain text, escaped).
    Paragraph(String),
    /// A table: header and rows of plain-text cells.
    Table {
        /// Column headings.
        header: Vec<String>,
        /// Rows.
        rows: Vec<Vec<String>>,
    },
    /// A figure: image path (relative), caption, and extra links (label, href).
    Figure {
        /// Image file, relative to the page.
        src: String,
        /// Caption.
        caption: String,
        /// Links shown under the caption.
        links: Vec<(String, String)>,
    },
    /// A bulleted list of plain-text items.
    List(Vec<String>),
    /// Links (label, href).
    Links(Vec<(String, String)>),
    /// Preformatted text.
    Pre(String),
}

/// A section with a heading.
#[derive(Debug, Clone)]
pub struct Section {
    /// Anchor id.
    pub id: String,
    /// Heading.
    pub heading: String,
    /// Content.
    pub blocks: Vec<Block>,
}

/// A page.
#[derive(Debug, Clone)]
pub struct Page {
    /// Title.
    pub title: String,
    /// Lead paragraph.
    pub lead: String,
    /// Sections.
    pub sections: Vec<Section>,
}

/// Escape text for HTML.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

const CSS: &str = "body{font-family:DejaVu Sans,Helvetica,Arial,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#111;line-height:1.45}
h1{font-size:1.7em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}h3{margin-top:1.5em}
table{border-collapse:collapse;margin:.8em 0;font-size:.9em}td,th{border:1px solid #ccc;padding:.25em .5em;text-align:right}
th{background:#f3f3f3}td:first-child,th:first-child{text-align:left}
figure{margin:1.5em 0}figure img{max-width:100%;border:1px solid #ddd}figcaption{font-size:.95em;margin-top:.4em}
nav a{margin-right:1em}pre{background:#f6f6f6;padding:.8em;overflow-x:auto;font-size:.85em}.links a{margin-right:1em;font-size:.9em}";

/// Render the page as HTML.
pub fn render(page: &Page) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title><style>{CSS}</style></head><body>",
        esc(&page.title)
    );
    let _ = writeln!(s, "<h1>{}</h1>\n<p>{}</p>", esc(&page.title), esc(&page.lead));
    let _ = writeln!(
        s,
        "<nav>{}</nav>",
        page.sections
            .iter()
            .map(|x| format!("<a href=\"#{}\">{}</a>", esc(&x.id), esc(&x.heading)))
            .collect::<Vec<_>>()
            .join(" ")
    );
    for sec in &page.sections {
        let _ = writeln!(s, "<h2 id=\"{}\">{}</h2>", esc(&sec.id), esc(&sec.heading));
        for b in &sec.blocks {
            render_block(&mut s, b);
        }
    }
    let _ = writeln!(s, "</body></html>");
    s
}

fn render_block(s: &mut String, b: &Block) {
    match b {
        Block::Paragraph(p) => {
            let _ = writeln!(s, "<p>{}</p>", esc(p));
        }
        Block::Table { header, rows } => {
            let _ = writeln!(
                s,
                "<table><tr>{}</tr>",
                header
                    .iter()
                    .map(|h| format!("<th>{}</th>", esc(h)))
                    .collect::<String>()
            );
            for r in rows {
                let _ = writeln!(
                    s,
                    "<tr>{}</tr>",
                    r.iter().map(|c| format!("<td>{}</td>", esc(c))).collect::<String>()
                );
            }
            let _ = writeln!(s, "</table>");
        }
        Block::Figure { src, caption, links } => {
            let _ = writeln!(
                s,
                "<figure><img src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption><div class=\"links\">{}</div></figure>",
                esc(src),
                esc(caption),
                esc(caption),
                links
                    .iter()
                    .map(|(l, h)| format!("<a href=\"{}\">{}</a>", esc(h), esc(l)))
                    .collect::<String>()
            );
        }
        Block::List(items) => {
            let _ = writeln!(
                s,
                "<ul>{}</ul>",
                items.iter().map(|i| format!("<li>{}</li>", esc(i))).collect::<String>()
            );
        }
        Block::Links(links) => {
            let _ = writeln!(
                s,
                "<p class=\"links\">{}</p>",
                links
                    .iter()
                    .map(|(l, h)| format!("<a href=\"{}\">{}</a>", esc(h), esc(l)))
                    .collect::<String>()
            );
        }
        Block::Pre(t) => {
            let _ = writeln!(s, "<pre>{}</pre>", esc(t));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_and_renders() {
        let p = Page {
            title: "a < b".into(),
            lead: "x & y".into(),
            sections: vec![Section {
                id: "s".into(),
                heading: "S".into(),
                blocks: vec![Block::Table {
                    header: vec!["h".into()],
                    rows: vec![vec!["<td>".into()]],
                }],
            }],
        };
        let h = render(&p);
        assert!(h.contains("a &lt; b") && h.contains("&lt;td&gt;") && h.starts_with("<!DOCTYPE html>"));
    }
}

//! Self-contained HTML reports (`index.html` of `spacearm reproduce`, and
//! the reports of later analyses): a page of sections, each a list of
//! blocks (paragraphs, tables, figures with captions).

pub mod alternate;
pub mod chapter3;
pub mod chapter4;
pub mod diagnose;
pub mod findings;
pub mod reconcile;
pub mod thrust;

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
    /// A paragraph of text and links.
    Rich(Vec<Inline>),
    /// Cards side by side where the page is wide enough (the findings of
    /// each experiment), each a heading and a list.
    Cards(Vec<Card>),
    /// Blocks shown on request (a summary line that opens them).
    Details(String, Vec<Block>),
}

/// A piece of a paragraph: text, or a link.
#[derive(Debug, Clone, PartialEq)]
pub enum Inline {
    /// Plain text (escaped).
    Text(String),
    /// A link (label, href).
    Link(String, String),
    /// Bold text (escaped).
    Strong(String),
}

/// A card: a heading and a list of items.
#[derive(Debug, Clone, PartialEq)]
pub struct Card {
    /// Heading.
    pub title: Vec<Inline>,
    /// Items of its list.
    pub items: Vec<Vec<Inline>>,
}

fn inline(v: &[Inline]) -> String {
    v.iter()
        .map(|i| match i {
            Inline::Text(t) => esc(t),
            Inline::Link(l, h) => format!("<a href=\"{}\">{}</a>", esc(h), esc(l)),
            Inline::Strong(t) => format!("<strong>{}</strong>", esc(t)),
        })
        .collect()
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

/// The section that opens a page with its answer: rendered before the
/// table of contents.
pub const FINDINGS_ID: &str = "findings";

const CSS: &str = "*{box-sizing:border-box}
body{font-family:DejaVu Sans,Helvetica,Arial,sans-serif;max-width:1320px;margin:1.2em auto;padding:0 1em;color:#111;line-height:1.45;overflow-wrap:break-word}
h1{font-size:1.6em;margin:.2em 0 .3em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}h3{margin-top:1.5em}
p.lead{margin:.3em 0 .6em}
.scroll{overflow-x:auto;max-width:100%}
table{border-collapse:collapse;margin:.8em 0;font-size:.9em}td,th{border:1px solid #ccc;padding:.25em .5em;text-align:right}
th{background:#f3f3f3}td:first-child,th:first-child{text-align:left}
.figs{display:grid;grid-template-columns:repeat(auto-fill,minmax(min(100%,560px),1fr));gap:1em 1.5em;margin:1em 0}
figure{margin:0}img{max-width:100%;height:auto}figure img{border:1px solid #ddd;display:block}figcaption{font-size:.9em;margin-top:.4em}
nav{font-size:.9em;margin:1.5em 0}nav a{margin-right:1em;display:inline-block}pre{background:#f6f6f6;padding:.8em;overflow-x:auto;font-size:.85em}.links a{margin-right:1em;font-size:.9em}
#findings{margin-top:.6em}#findings h2{margin-top:.4em}
.cards{display:grid;grid-template-columns:repeat(auto-fit,minmax(min(100%,380px),1fr));gap:.8em;margin:.6em 0}
.card{border:1px solid #ccd;border-radius:4px;padding:.4em .8em;background:#fafbff;font-size:.92em}
.card h3{margin:.2em 0 .3em;font-size:1.05em}summary{cursor:pointer;margin:.8em 0;color:#124}.card ul{margin:.2em 0;padding-left:1.1em}.card li{margin:.25em 0}";

/// Render the page as HTML.
pub fn render(page: &Page) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>{}</title><style>{CSS}</style></head><body>",
        esc(&page.title)
    );
    let _ = writeln!(
        s,
        "<h1>{}</h1>\n<p class=\"lead\">{}</p>",
        esc(&page.title),
        esc(&page.lead)
    );
    // The findings first, then the contents and the rest.
    let (first, rest): (Vec<&Section>, Vec<&Section>) = page.sections.iter().partition(|x| x.id == FINDINGS_ID);
    for sec in &first {
        render_section(&mut s, sec);
    }
    let _ = writeln!(
        s,
        "<nav>Contents: {}</nav>",
        rest.iter()
            .map(|x| format!("<a href=\"#{}\">{}</a>", esc(&x.id), esc(&x.heading)))
            .collect::<Vec<_>>()
            .join(" ")
    );
    for sec in rest {
        render_section(&mut s, sec);
    }
    let _ = writeln!(s, "</body></html>");
    s
}

fn render_section(s: &mut String, sec: &Section) {
    let _ = writeln!(s, "<section id=\"{}\"><h2>{}</h2>", esc(&sec.id), esc(&sec.heading));
    render_blocks(s, &sec.blocks);
    let _ = writeln!(s, "</section>");
}

/// Blocks in order; consecutive figures share a grid (two columns where
/// the page is wide).
fn render_blocks(s: &mut String, blocks: &[Block]) {
    let mut k = 0;
    while k < blocks.len() {
        if matches!(blocks[k], Block::Figure { .. }) {
            let _ = writeln!(s, "<div class=\"figs\">");
            while k < blocks.len() && matches!(blocks[k], Block::Figure { .. }) {
                render_block(s, &blocks[k]);
                k += 1;
            }
            let _ = writeln!(s, "</div>");
        } else {
            render_block(s, &blocks[k]);
            k += 1;
        }
    }
}

fn render_block(s: &mut String, b: &Block) {
    match b {
        Block::Paragraph(p) => {
            let _ = writeln!(s, "<p>{}</p>", esc(p));
        }
        Block::Table { header, rows } => {
            let _ = writeln!(
                s,
                "<div class=\"scroll\"><table><tr>{}</tr>",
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
            let _ = writeln!(s, "</table></div>");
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
        Block::Rich(v) => {
            let _ = writeln!(s, "<p>{}</p>", inline(v));
        }
        Block::Cards(cards) => {
            let _ = writeln!(s, "<div class=\"cards\">");
            for c in cards {
                let _ = writeln!(
                    s,
                    "<div class=\"card\"><h3>{}</h3><ul>{}</ul></div>",
                    inline(&c.title),
                    c.items
                        .iter()
                        .map(|i| format!("<li>{}</li>", inline(i)))
                        .collect::<String>()
                );
            }
            let _ = writeln!(s, "</div>");
        }
        Block::Details(summary, blocks) => {
            let _ = writeln!(s, "<details><summary>{}</summary>", esc(summary));
            render_blocks(s, blocks);
            let _ = writeln!(s, "</details>");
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
        assert!(h.contains("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"));
        assert!(
            h.contains("<div class=\"scroll\"><table>"),
            "wide tables scroll in their own box"
        );
    }

    fn figure(n: usize) -> Block {
        Block::Figure {
            src: format!("f{n}.png"),
            caption: format!("F{n}"),
            links: vec![],
        }
    }

    /// The findings come first, before the contents and any figure, however
    /// the sections are ordered; consecutive figures share one grid.
    #[test]
    fn findings_open_the_page() {
        let p = Page {
            title: "t".into(),
            lead: "l".into(),
            sections: vec![
                Section {
                    id: "a".into(),
                    heading: "A".into(),
                    blocks: vec![figure(1), figure(2), Block::Paragraph("x".into()), figure(3)],
                },
                Section {
                    id: FINDINGS_ID.into(),
                    heading: "Findings".into(),
                    blocks: vec![Block::Cards(vec![Card {
                        title: vec![Inline::Link("A <1>".into(), "#a".into())],
                        items: vec![vec![Inline::Strong("s".into()), Inline::Text(" & t".into())]],
                    }])],
                },
            ],
        };
        let h = render(&p);
        let f = h.find("id=\"findings\"").unwrap();
        assert!(f < h.find("<nav").unwrap() && f < h.find("<img").unwrap());
        assert!(h.contains("<a href=\"#a\">A &lt;1&gt;</a>") && h.contains("<strong>s</strong> &amp; t"));
        assert_eq!(h.matches("<div class=\"figs\">").count(), 2);
        assert!(
            !h[h.find("<nav").unwrap()..].contains("#findings"),
            "the contents list the rest"
        );
    }
}

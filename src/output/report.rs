//! `report.html`: one self-contained page per analysis — title and source,
//! sections of facts (tables, lists, text), the plots inline as SVG, and
//! optionally the motion with play/pause and a time scrubber.
//!
//! The page loads nothing: its style sheet, script and data are inline, so
//! it works offline from `file://`. Any analysis builds a [`Report`] and
//! writes it with [`write_html`]; `cmech run` builds its page in
//! [`crate::output::run_report`].

use crate::output::motion::Animation;
use std::io::{self, Write};

/// One page.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Page title (the mechanism's title, or name).
    pub title: String,
    /// The source file as given on the command line.
    pub source: String,
    /// What made the page, e.g. `cmech 0.1.0 run`.
    pub generator: String,
    /// Facts, in order.
    pub sections: Vec<Section>,
    /// The motion, if shapes were recorded.
    pub animation: Option<Animation>,
    /// Plots, in order.
    pub plots: Vec<Plot>,
}

impl Report {
    /// An empty page for `title`, from `source`, written by `cmech <what>`.
    pub fn new(title: &str, source: &str, what: &str) -> Report {
        Report {
            title: title.into(),
            source: source.into(),
            generator: format!("cmech {} {what}", env!("CARGO_PKG_VERSION")),
            sections: Vec::new(),
            animation: None,
            plots: Vec::new(),
        }
    }

    /// The page with one more section.
    pub fn section(mut self, id: &str, heading: &str, body: Body) -> Report {
        self.sections.push(Section {
            id: id.into(),
            heading: heading.into(),
            body,
        });
        self
    }

    /// The page with one more plot.
    pub fn plot(mut self, caption: &str, svg: String) -> Report {
        self.plots.push(Plot {
            caption: caption.into(),
            svg,
        });
        self
    }

    /// The page as HTML (see [`write_html`]).
    pub fn html(&self) -> io::Result<String> {
        let mut buf = Vec::new();
        write_html(&mut buf, self)?;
        String::from_utf8(buf).map_err(io::Error::other)
    }
}

/// A headed block of facts; `id` names it for [`replace_section`].
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// Anchor name (letters, digits, `-`).
    pub id: String,
    /// Heading.
    pub heading: String,
    /// Content.
    pub body: Body,
}

/// What a section holds (all text is escaped when written).
#[derive(Debug, Clone, PartialEq)]
pub enum Body {
    /// Label–value rows.
    Facts(Vec<(String, String)>),
    /// A table with a header row.
    Table {
        /// Column headings.
        header: Vec<String>,
        /// Rows of cells.
        rows: Vec<Vec<String>>,
    },
    /// A bulleted list; `empty` is shown when it has no items.
    List {
        /// Items.
        items: Vec<String>,
        /// Shown for an empty list.
        empty: String,
    },
    /// A paragraph.
    Text(String),
    /// Preformatted text (e.g. a printed table).
    Pre(String),
}

/// A plot shown inline.
#[derive(Debug, Clone, PartialEq)]
pub struct Plot {
    /// Caption, e.g. the file it was also written to.
    pub caption: String,
    /// The SVG document.
    pub svg: String,
}

/// Escape text for HTML/XML content and attribute values.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

const STYLE: &str = include_str!("report.css");
const SCRIPT: &str = include_str!("report.js");

/// The HTML of one section, between its markers.
pub fn section_html(s: &Section) -> String {
    let mut h = format!(
        "<section id=\"{}\"><h2>{}</h2>\n",
        escape(&s.id),
        escape(&s.heading)
    );
    match &s.body {
        Body::Facts(rows) => {
            h.push_str("<table class=\"facts\">\n");
            for (k, v) in rows {
                h.push_str(&format!(
                    "<tr><th>{}</th><td>{}</td></tr>\n",
                    escape(k),
                    escape(v)
                ));
            }
            h.push_str("</table>\n");
        }
        Body::Table { header, rows } => {
            h.push_str("<table class=\"grid\">\n<tr>");
            for c in header {
                h.push_str(&format!("<th>{}</th>", escape(c)));
            }
            h.push_str("</tr>\n");
            for r in rows {
                h.push_str("<tr>");
                for c in r {
                    h.push_str(&format!("<td>{}</td>", escape(c)));
                }
                h.push_str("</tr>\n");
            }
            h.push_str("</table>\n");
        }
        Body::List { items, empty } => {
            if items.is_empty() {
                h.push_str(&format!("<p class=\"none\">{}</p>\n", escape(empty)));
            } else {
                h.push_str("<ul>\n");
                for i in items {
                    h.push_str(&format!("<li>{}</li>\n", escape(i)));
                }
                h.push_str("</ul>\n");
            }
        }
        Body::Text(t) => h.push_str(&format!("<p>{}</p>\n", escape(t))),
        Body::Pre(t) => h.push_str(&format!("<pre>{}</pre>\n", escape(t))),
    }
    h.push_str("</section>");
    h
}

fn end_marker(id: &str) -> String {
    format!("<!--/{}-->", escape(id))
}

/// `html` (a page from [`write_html`]) with the section of `s.id` replaced
/// by `s`; `None` if the page has no such section.
pub fn replace_section(html: &str, s: &Section) -> Option<String> {
    let start = html.find(&format!("<section id=\"{}\">", escape(&s.id)))?;
    let marker = end_marker(&s.id);
    let end = start + html[start..].find(&marker)?;
    Some(format!(
        "{}{}{}",
        &html[..start],
        section_html(s),
        &html[end..]
    ))
}

/// The inline SVG of a plot: without an XML prolog, sized by the page.
fn inline_svg(svg: &str) -> &str {
    svg.find("<svg").map_or(svg, |i| &svg[i..])
}

/// The animation's stage and controls.
fn animation_html(a: &Animation) -> io::Result<String> {
    let mut links = String::new();
    for (l, color) in a.colors.iter().enumerate() {
        links.push_str(&format!(
            "<polyline class=\"link\" data-link=\"{l}\" points=\"\" fill=\"none\" stroke=\"{color}\" stroke-width=\"3\" stroke-linejoin=\"round\" stroke-linecap=\"round\" vector-effect=\"non-scaling-stroke\"/>\n"
        ));
    }
    let json = serde_json::to_string(a).map_err(io::Error::other)?;
    // `</` cannot end the script element early: JSON allows `\/`.
    let json = json.replace("</", "<\\/");
    let n = a.times.len();
    Ok(format!(
        r#"<section id="motion"><h2>Motion</h2>
<div class="motion">
<div class="stage"><svg id="stage" viewBox="{vb}" preserveAspectRatio="xMidYMid meet" role="img" aria-label="deformed mechanism">
{ground}{links}</svg>
<div class="controls"><button id="play" type="button">Play</button>
<input id="scrub" type="range" min="0" max="{max}" step="1" value="0" aria-label="time">
<span id="frame">frame 1 of {n}</span></div></div>
<div class="readout"><p id="time" class="time">t = </p>
<table id="values" class="facts"></table>
<p id="balance" class="balance"></p></div>
</div>
<script type="application/json" id="animation-data">{json}</script>
</section>
"#,
        vb = a.stage.view_box(),
        ground = a.ground_svg,
        max = n.saturating_sub(1),
    ))
}

/// Write `r` as a self-contained HTML page.
pub fn write_html(w: &mut impl Write, r: &Report) -> io::Result<()> {
    let title = escape(&r.title);
    write!(
        w,
        r#"<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{title} — cmech report</title>
<link rel="icon" href="data:,">
<style>
{STYLE}</style>
</head>
<body>
<header><h1>{title}</h1>
<p>Source: <code id="source">{}</code> · written by {}</p></header>
<main>
"#,
        escape(&r.source),
        escape(&r.generator)
    )?;
    if let Some(a) = &r.animation {
        w.write_all(animation_html(a)?.as_bytes())?;
    }
    w.write_all(b"<div class=\"sections\">\n")?;
    for s in &r.sections {
        writeln!(w, "{}{}", section_html(s), end_marker(&s.id))?;
    }
    w.write_all(b"</div>\n")?;
    if !r.plots.is_empty() {
        w.write_all(b"<section id=\"plots\"><h2>Plots</h2>\n")?;
        for p in &r.plots {
            writeln!(
                w,
                "<figure>{}<figcaption>{}</figcaption></figure>",
                inline_svg(&p.svg),
                escape(&p.caption)
            )?;
        }
        w.write_all(b"</section>\n")?;
    }
    write!(
        w,
        "</main>\n<script>\n{SCRIPT}</script>\n</body>\n</html>\n"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn page() -> Report {
        Report {
            title: "Rod <test>".into(),
            source: "rod.mech".into(),
            generator: "cmech test".into(),
            sections: vec![
                Section {
                    id: "run".into(),
                    heading: "Run".into(),
                    body: Body::Facts(vec![("steps".into(), "4".into())]),
                },
                Section {
                    id: "error-estimate".into(),
                    heading: "Error estimate".into(),
                    body: Body::Text("not estimated".into()),
                },
                Section {
                    id: "warnings".into(),
                    heading: "Warnings".into(),
                    body: Body::List {
                        items: vec![],
                        empty: "none".into(),
                    },
                },
            ],
            animation: None,
            plots: vec![Plot {
                caption: "energy.svg".into(),
                svg: "<?xml version=\"1.0\"?><svg xmlns=\"http://www.w3.org/2000/svg\"></svg>"
                    .into(),
            }],
        }
    }

    #[test]
    fn page_is_self_contained_and_escaped() {
        let mut buf = Vec::new();
        write_html(&mut buf, &page()).unwrap();
        let h = String::from_utf8(buf).unwrap();
        assert!(h.contains("<h1>Rod &lt;test&gt;</h1>"));
        assert!(h.contains("<tr><th>steps</th><td>4</td></tr>"));
        assert!(h.contains("<figure><svg xmlns"), "prolog stripped");
        assert!(!h.contains("<?xml"));
        // nothing is fetched: no src= or external href
        assert!(!h.contains(" src="));
        assert_eq!(h.matches("href=").count(), 1, "only the empty data: icon");
        assert!(h.contains("<p class=\"none\">none</p>"));
    }

    #[test]
    fn builder_adds_in_order() {
        let r = Report::new("T", "t.mech", "study")
            .section("a", "A", Body::Text("x".into()))
            .section("b", "B", Body::Pre("y".into()))
            .plot("p.svg", "<svg/>".into());
        assert_eq!(
            r.generator,
            format!("cmech {} study", env!("CARGO_PKG_VERSION"))
        );
        let h = r.html().unwrap();
        assert!(h.find("<h2>A</h2>").unwrap() < h.find("<h2>B</h2>").unwrap());
        assert!(h.contains("<pre>y</pre>"));
        assert!(h.contains("<figure><svg/><figcaption>p.svg</figcaption></figure>"));
        assert!(
            !h.contains("<section id=\"motion\">"),
            "no motion section without frames"
        );
    }

    #[test]
    fn a_section_can_be_replaced_later() {
        let mut buf = Vec::new();
        write_html(&mut buf, &page()).unwrap();
        let h = String::from_utf8(buf).unwrap();
        let new = Section {
            id: "error-estimate".into(),
            heading: "Error estimate".into(),
            body: Body::Table {
                header: vec!["column".into()],
                rows: vec![vec!["tip.x".into()]],
            },
        };
        let h2 = replace_section(&h, &new).unwrap();
        assert!(!h2.contains("not estimated"));
        assert!(h2.contains("<td>tip.x</td>"));
        assert!(h2.contains("<h2>Warnings</h2>"), "the rest is kept");
        assert_eq!(h2.matches("<h2>Error estimate</h2>").count(), 1);
        let missing = Section {
            id: "nope".into(),
            ..new
        };
        assert!(replace_section(&h, &missing).is_none());
    }
}

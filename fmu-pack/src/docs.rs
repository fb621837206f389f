//! documentation/index.html of each FMU, generic over the FMU list.
//!
//! Everything FMU-specific comes from two places, so that a new FMU needs no change here:
//! - its registry entry (`rollerscrew::registry::FMUS`, which build.rs generates from the same
//!   tables as the FMU's modelDescription.xml): name, description, default experiment, and
//!   every variable, by its group of `modelDescription/common.xml`, with unit, display unit,
//!   start, range and description; the capability flags are `rollerscrew::generated::
//!   COSIMULATION`, the list build.rs writes into every modelDescription.xml;
//! - its prose, read at pack time from `fmu-pack/doc/<modelIdentifier>.md` (Markdown). The
//!   prose may pull in shared pages with a line `<!-- include physics.md -->`; those are
//!   rendered in place as sections of the page, each once (links to them become in-page
//!   links).
//!
//! An FMU without a prose file gets the generic page: what its registry entry says and
//! nothing else. The prose is CommonMark with GitHub's tables, parsed by `pulldown-cmark`,
//! whose events are adjusted before its HTML writer runs: headings go one level down (the
//! page has its own h1) and get ids, a link to a file that is not in the page keeps only its
//! text, an image shows only if it is packed beside the page, raw HTML blocks pass through,
//! and of inline HTML the tags `sub`, `sup`, `i`, `b`, `em`, `strong`, `br` and `span` (any
//! other tag, such as a placeholder `<modelIdentifier>` in a sentence, stays text). Comments
//! (`<!-- ... -->`, including the `generated:begin/end` markers) are dropped. Raw HTML is made
//! XML (void tags closed, HTML's named entities as numeric references), so the output is
//! well-formed XHTML (parsable as XML).

use pulldown_cmark::{CowStr, Event, HeadingLevel, Options, Parser, Tag, TagEnd};
use rollerscrew::generated::{COSIMULATION, GROUP_DOCS};
use rollerscrew::registry::FmuEntry;
use rollerscrew::variables::{display_factor, Causality, VarInfo, VarType, Variability};
use std::fmt::Write;
use std::path::{Path, PathBuf};

fn doc_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("doc")
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn slug(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        if c.is_alphanumeric() {
            out.extend(c.to_lowercase());
        } else if !out.ends_with('-') && !out.is_empty() {
            out.push('-');
        }
    }
    out.trim_end_matches('-').to_string()
}

// ---------------------------------------------------------------------------------------
// The variables, from the registry (the names are those of modelDescription.xml)

fn causality(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
    }
}

fn variability(v: Variability) -> &'static str {
    match v {
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

fn type_name(t: VarType) -> &'static str {
    match t {
        VarType::Real => "Real",
        VarType::Integer => "Integer",
        VarType::Boolean => "Boolean",
    }
}

/// A bound as build.rs writes it into modelDescription.xml: an Integer's as an integer, a
/// Real's in Rust's shortest round-trip form; "" for none.
fn bound(v: &VarInfo, x: Option<f64>) -> String {
    match x {
        None => String::new(),
        Some(x) if v.ty == VarType::Integer => (x as i64).to_string(),
        Some(x) => format!("{x:?}"),
    }
}

fn fmt_sig(x: f64) -> String {
    let s = format!("{:.6}", x);
    let s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// A value in SI followed by its display value, e.g. "0.02 (20 mm)".
fn shown(v: &VarInfo, si: &str) -> String {
    if si.is_empty() || v.display_unit.is_empty() {
        return si.to_string();
    }
    match (si.parse::<f64>(), display_factor(v.unit, v.display_unit)) {
        (Ok(x), Some(f)) => format!("{si} ({} {})", fmt_sig(x * f), v.display_unit),
        _ => si.to_string(),
    }
}

/// Whether modelDescription.xml's `<CoSimulation>` sets flag `k`.
fn capability(k: &str) -> bool {
    COSIMULATION.iter().any(|(a, v)| *a == k && *v == "true")
}

/// The capabilities in words, e.g. "FMI 2.0 Co-Simulation, many instances per process".
fn capabilities() -> String {
    let mut caps = vec!["FMI 2.0 Co-Simulation"];
    if !capability("canBeInstantiatedOnlyOncePerProcess") {
        caps.push("many instances per process");
    }
    if capability("canGetAndSetFMUstate") {
        caps.push("FMU state get and set");
    }
    if capability("canSerializeFMUstate") {
        caps.push("FMU state serialization");
    }
    if capability("canHandleVariableCommunicationStepSize") {
        caps.push("variable communication step size");
    }
    caps.join(", ")
}

// ---------------------------------------------------------------------------------------
// Markdown to XHTML: pulldown-cmark's events, adjusted, then its HTML writer

/// The inline HTML tags the prose may use (in sentences; any other tag stays text).
const INLINE_TAGS: [&str; 8] = ["sub", "sup", "i", "b", "em", "strong", "br", "span"];

/// HTML's void elements, which XML needs closed (`<br/>`).
const VOID_TAGS: [&str; 8] = ["br", "hr", "img", "wbr", "col", "area", "source", "input"];

/// Raw HTML made XML: void tags closed, HTML's named entities (XML knows only `&amp;`,
/// `&lt;`, `&gt;`, `&quot;`, `&apos;`) as numeric references, and a `<` or `&` that starts no
/// tag or entity escaped.
fn xhtml(raw: &str) -> String {
    let mut out = String::with_capacity(raw.len());
    let mut rest = raw;
    while let Some(p) = rest.find(['<', '&']) {
        out.push_str(&rest[..p]);
        rest = &rest[p..];
        let n = if rest.starts_with('<') {
            xhtml_tag(rest, &mut out)
        } else {
            xhtml_entity(rest, &mut out)
        };
        rest = &rest[n..];
    }
    out.push_str(rest);
    out
}

/// Writes the tag `s` starts with (or an escaped `<`); returns the bytes it took.
fn xhtml_tag(s: &str, out: &mut String) -> usize {
    let opens = s[1..].starts_with(|c: char| c.is_ascii_alphabetic() || c == '/' || c == '!');
    let Some(end) = s.find('>').filter(|_| opens) else {
        out.push_str("&lt;");
        return 1;
    };
    let tag = &s[..=end];
    let name: String = tag[1..]
        .chars()
        .take_while(char::is_ascii_alphanumeric)
        .collect();
    if VOID_TAGS.contains(&name.to_ascii_lowercase().as_str()) && !tag.ends_with("/>") {
        out.push_str(tag[..end].trim_end());
        out.push_str("/>");
    } else {
        out.push_str(tag);
    }
    end + 1
}

/// Writes the entity `s` starts with: one of XML's as it is, an HTML one (numeric or named,
/// decoded by pulldown-cmark, which has HTML's table) as numeric references, anything else
/// as an escaped `&`; returns the bytes it took.
fn xhtml_entity(s: &str, out: &mut String) -> usize {
    let len = s[1..]
        .find(|c: char| !c.is_ascii_alphanumeric() && c != '#')
        .map_or(s.len(), |e| e + 1);
    if len > 1 && s[len..].starts_with(';') {
        let ent = &s[..=len];
        if matches!(&ent[1..len], "amp" | "lt" | "gt" | "quot" | "apos") {
            out.push_str(ent);
            return len + 1;
        }
        if let Some(text) = decoded_entity(ent) {
            for c in text.chars() {
                write!(out, "&#{};", c as u32).unwrap();
            }
            return len + 1;
        }
    }
    out.push_str("&amp;");
    1
}

/// The characters an HTML entity such as "&nbsp;" stands for, as CommonMark reads it.
fn decoded_entity(ent: &str) -> Option<String> {
    let mut text = String::new();
    for e in Parser::new(ent) {
        match e {
            Event::Text(t) => text.push_str(&t),
            Event::Start(Tag::Paragraph) | Event::End(TagEnd::Paragraph) => {}
            _ => return None,
        }
    }
    (!text.is_empty() && text != ent).then_some(text)
}

/// A piece of raw HTML: markup, or the body of a comment.
enum Piece<'a> {
    Html(&'a str),
    Comment(&'a str),
}

fn split_comments(raw: &str) -> Vec<Piece<'_>> {
    let mut out = Vec::new();
    let mut rest = raw;
    while let Some(p) = rest.find("<!--") {
        out.push(Piece::Html(&rest[..p]));
        let body = &rest[p + 4..];
        let e = body.find("-->").unwrap_or(body.len());
        out.push(Piece::Comment(&body[..e]));
        rest = body.get(e + 3..).unwrap_or("");
    }
    out.push(Piece::Html(rest));
    out
}

/// The file a comment `<!-- include physics.md -->` pulls in.
fn include_directive(comment: &str) -> Option<&str> {
    comment.trim().strip_prefix("include ").map(str::trim)
}

/// An inline HTML tag of the prose: one of [`INLINE_TAGS`] made XML, a comment dropped, any
/// other tag as text.
fn inline_html(raw: CowStr<'_>) -> Option<Event<'_>> {
    if raw.starts_with("<!--") {
        return None;
    }
    let name: String = raw
        .trim_start_matches(['<', '/'])
        .chars()
        .take_while(char::is_ascii_alphanumeric)
        .collect();
    Some(if INLINE_TAGS.contains(&name.as_str()) {
        Event::InlineHtml(xhtml(&raw).into())
    } else {
        Event::Text(raw)
    })
}

/// The text of a heading's events (for its id).
fn plain_text(events: &[Event]) -> String {
    let mut s = String::new();
    for e in events {
        if let Event::Text(t) | Event::Code(t) = e {
            s.push_str(t);
        }
    }
    s
}

fn shifted(level: HeadingLevel, shift: usize) -> HeadingLevel {
    HeadingLevel::try_from((level as usize + shift).min(6)).unwrap_or(HeadingLevel::H6)
}

/// Every raw HTML block and inline tag of `text`, each whole (pulldown-cmark hands a block
/// over line by line).
fn raw_html(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut block: Option<String> = None;
    for e in Parser::new_ext(text, Options::ENABLE_TABLES) {
        match e {
            Event::Start(Tag::HtmlBlock) => block = Some(String::new()),
            Event::End(TagEnd::HtmlBlock) => out.extend(block.take()),
            Event::Html(h) if block.is_some() => block.get_or_insert_default().push_str(&h),
            Event::Html(h) | Event::InlineHtml(h) => out.push(h.into_string()),
            _ => {}
        }
    }
    out
}

/// The shared pages a prose file includes (so that links to them can be made in-page first).
fn includes(text: &str, dir: &Path, seen: &mut Vec<String>) {
    for raw in raw_html(text) {
        for piece in split_comments(&raw) {
            let Piece::Comment(c) = piece else { continue };
            let Some(f) = include_directive(c) else {
                continue;
            };
            if !seen.iter().any(|s| s == f) {
                if let Ok(sub) = std::fs::read_to_string(dir.join(f)) {
                    seen.push(f.to_string());
                    includes(&sub, dir, seen);
                }
            }
        }
    }
}

struct Renderer<'a> {
    dir: PathBuf,
    /// Files rendered into this page: links to them become in-page links.
    included: Vec<String>,
    /// The included files already rendered: each once, so that its ids are once in the page
    /// (and a file that includes itself ends).
    rendered: Vec<String>,
    /// Images available in documentation/ (the packed plots).
    assets: &'a [String],
}

impl Renderer<'_> {
    /// XHTML of Markdown `text`; `shift` is added to heading levels.
    fn render(&mut self, text: &str, shift: usize) -> String {
        let events = self.events(text, shift);
        let mut out = String::new();
        pulldown_cmark::html::push_html(&mut out, events.into_iter());
        if !out.ends_with('\n') {
            out.push('\n');
        }
        out
    }

    /// The events of `text` as the page shows them (see the module docs).
    fn events<'t>(&mut self, text: &'t str, shift: usize) -> Vec<Event<'t>> {
        let mut out: Vec<Event> = Vec::new();
        // The open heading's start in `out`, the open links (kept or not), the open image
        // (its source and alt text so far), the open HTML block's text.
        let mut heading = None;
        let mut links: Vec<bool> = Vec::new();
        let mut image: Option<(CowStr, String)> = None;
        let mut block: Option<String> = None;
        for event in Parser::new_ext(text, Options::ENABLE_TABLES) {
            if let Some((src, alt)) = image.as_mut() {
                match event {
                    Event::End(TagEnd::Image) => {
                        out.push(Event::InlineHtml(self.image(src, alt).into()));
                        image = None;
                    }
                    Event::Text(t) | Event::Code(t) => alt.push_str(&t),
                    _ => {}
                }
                continue;
            }
            match event {
                Event::Start(Tag::HtmlBlock) => block = Some(String::new()),
                Event::Html(h) if block.is_some() => block.get_or_insert_default().push_str(&h),
                Event::End(TagEnd::HtmlBlock) => {
                    let html = self.html_block(&block.take().unwrap_or_default(), shift);
                    if !html.trim().is_empty() {
                        out.push(Event::Html(html.into()));
                    }
                }
                Event::Html(h) => out.push(Event::Html(xhtml(&h).into())),
                Event::InlineHtml(h) => out.extend(inline_html(h)),
                Event::Start(Tag::Heading {
                    level,
                    classes,
                    attrs,
                    ..
                }) => {
                    // The id is set at the heading's end, from its text.
                    heading = Some(out.len());
                    out.push(Event::Start(Tag::Heading {
                        level: shifted(level, shift),
                        id: None,
                        classes,
                        attrs,
                    }));
                }
                Event::End(TagEnd::Heading(level)) => {
                    if let Some(k) = heading.take() {
                        let title = slug(&plain_text(&out[k + 1..]));
                        if let Event::Start(Tag::Heading { id, .. }) = &mut out[k] {
                            *id = Some(title.into());
                        }
                    }
                    out.push(Event::End(TagEnd::Heading(shifted(level, shift))));
                }
                Event::Start(Tag::Link {
                    link_type,
                    dest_url,
                    title,
                    id,
                }) => match self.link_target(&dest_url) {
                    Some(dest) => {
                        links.push(true);
                        out.push(Event::Start(Tag::Link {
                            link_type,
                            dest_url: dest.into(),
                            title,
                            id,
                        }));
                    }
                    None => links.push(false),
                },
                Event::End(TagEnd::Link) => {
                    if links.pop().unwrap_or(false) {
                        out.push(event);
                    }
                }
                Event::Start(Tag::Image { dest_url, .. }) => {
                    image = Some((dest_url, String::new()))
                }
                e => out.push(e),
            }
        }
        out
    }

    /// Where a link of the prose goes in the page: a web address or an in-page anchor as it
    /// is, a file rendered into this page to its section (or the heading named); None for a
    /// file the FMU does not hold (the link's text stays, alone).
    fn link_target(&self, target: &str) -> Option<String> {
        if target.starts_with("http://") || target.starts_with("https://") {
            return Some(target.to_string());
        }
        let (file, anchor) = target.split_once('#').unwrap_or((target, ""));
        if file.is_empty() {
            return Some(format!("#{anchor}"));
        }
        let base = file.rsplit('/').next().unwrap_or(file);
        self.included.iter().any(|f| f == base).then(|| {
            if anchor.is_empty() {
                format!("#{}", slug(base.trim_end_matches(".md")))
            } else {
                format!("#{anchor}")
            }
        })
    }

    /// An image of the prose, if it is packed beside the page (else nothing).
    fn image(&self, src: &str, alt: &str) -> String {
        let base = src.rsplit('/').next().unwrap_or(src);
        if self.assets.iter().any(|a| a == base) {
            format!(
                "<img src=\"{}\" alt=\"{}\" style=\"max-width:100%\"/>",
                esc(base),
                esc(alt)
            )
        } else {
            String::new()
        }
    }

    /// A raw HTML block of the prose: its comments dropped (an include directive replaced by
    /// the page it names), the rest made XML.
    fn html_block(&mut self, raw: &str, shift: usize) -> String {
        let mut out = String::new();
        for piece in split_comments(raw) {
            match piece {
                Piece::Html(h) => out.push_str(&xhtml(h)),
                Piece::Comment(c) => {
                    if let Some(file) = include_directive(c) {
                        out.push_str(&self.include(file, shift));
                    }
                }
            }
        }
        out
    }

    fn include(&mut self, file: &str, shift: usize) -> String {
        if self.rendered.iter().any(|f| f == file) {
            return String::new();
        }
        self.rendered.push(file.to_string());
        let path = self.dir.join(file);
        let Ok(text) = std::fs::read_to_string(&path) else {
            eprintln!(
                "fmu-pack: {} not found, left out of the documentation",
                path.display()
            );
            return String::new();
        };
        let body = self.render(&text, shift);
        format!(
            "<section id=\"{}\">\n{body}</section>\n",
            slug(file.trim_end_matches(".md"))
        )
    }
}

// ---------------------------------------------------------------------------------------

fn caption(p: &str) -> &'static str {
    if p.ends_with("_shares.png") {
        "Load share of each engaged thread at the baseline load (default design)"
    } else if p.ends_with("_stiffness.png") {
        "Axial stiffness of the threads against load (default design)"
    } else if p.ends_with("_case_matrix.png") {
        "Case matrix: our results beside the paper's"
    } else if p.ends_with("_te_accuracy.png") {
        "Transmission error of the default experiment with the accuracy case of the transmission-error budget \
         (manufacturing errors of a stated quality) and its spectrum"
    } else if p.ends_with("_te.png") {
        "Transmission error of the default experiment and its spectrum in orders of the drive rotation"
    } else if p.ends_with("_bifurcation.png") {
        "Seed 000's study: bifurcation diagram over the frequency ratio, up and down sweeps with continuation"
    } else if p.ends_with("_global.png") {
        "Seed 000's study: global bifurcation diagram from several fresh starts"
    } else if p.ends_with("_basins.png") {
        "Seed 000's study: basins of attraction by simple cell mapping"
    } else if p.ends_with("_periodic.png")
        || p.ends_with("_period2.png")
        || p.ends_with("_chaotic.png")
    {
        "Seed 000's study: time history, spectrum, phase portrait and Poincaré section of one response"
    } else if p.ends_with("_gear_dte.png") {
        "Seed 000's study at roller level: dynamic transmission error of the roller gear against the drive speed"
    } else {
        "Default experiment"
    }
}

/// The page of FMU `fmu`; `assets` are the file names packed into documentation/ beside it.
pub fn index_html(fmu: &FmuEntry, assets: &[String]) -> String {
    let id = fmu.model_identifier;
    // The gear pair's time is non-dimensional (tau = omega_n t).
    let time_unit = match fmu.mechanism {
        "gear pair" => " (non-dimensional time tau)",
        _ => " s",
    };
    let dir = doc_dir();
    let prose = std::fs::read_to_string(dir.join(format!("{id}.md"))).ok();
    let mut h = String::new();
    write!(
        h,
        r#"<!DOCTYPE html>
<html xmlns="http://www.w3.org/1999/xhtml" lang="en"><head><meta charset="utf-8"/><title>{id}: {name}</title>
<style>body{{font-family:sans-serif;max-width:72em;margin:2em auto;padding:0 1em;line-height:1.45}}
table{{border-collapse:collapse;font-size:90%;margin:.5em 0}}td,th{{border:1px solid #bbb;padding:2px 6px;vertical-align:top}}
th{{background:#eee}}pre{{background:#f6f6f6;padding:.5em;overflow-x:auto}}
p.eq,div.eq{{margin:.4em 2em;font-family:serif;font-size:105%}}code{{font-size:92%}}</style></head><body>
<h1>{id}: {name}</h1>
<p>{}</p>
<p>{}.</p>
"#,
        esc(fmu.description),
        capabilities(),
        name = esc(fmu.model_name)
    )
    .unwrap();

    if let Some(text) = &prose {
        let mut r = Renderer {
            dir: dir.clone(),
            included: Vec::new(),
            rendered: Vec::new(),
            assets,
        };
        includes(text, &dir, &mut r.included);
        h.push_str(&r.render(text, 1));
    }

    // As modelDescription.xml writes the DefaultExperiment (build.rs: shortest round trip).
    let x = fmu.default_experiment;
    writeln!(
        h,
        "<h2 id=\"default-experiment\">Default experiment</h2><p>start {:?}{time_unit}, stop {:?}{time_unit}, communication step {:?}{time_unit}. \
         With no inputs set, the inputs keep their start values (table below).</p>",
        x.start, x.stop, x.step
    )
    .unwrap();
    for p in assets.iter().filter(|p| p.ends_with(".png")) {
        let c = caption(p);
        writeln!(
            h,
            "<figure><img src=\"{}\" alt=\"{c}\" style=\"max-width:100%\"/><figcaption>{c}</figcaption></figure>",
            esc(p)
        )
        .unwrap();
    }

    variable_tables(&mut h, fmu.variables);
    h.push_str("</body></html>\n");
    h
}

/// The variable tables of the page, one per group of `modelDescription/common.xml`, in the
/// order of the groups' first variables.
fn variable_tables(h: &mut String, vars: &[VarInfo]) {
    h.push_str("<h2 id=\"variables\">Variables</h2>\n<p>Every variable of the model description, by group; values in SI units with the display value in parentheses.</p>\n");
    let mut groups: Vec<&str> = Vec::new();
    for v in vars {
        if !groups.contains(&v.group) {
            groups.push(v.group);
        }
    }
    for g in groups {
        let doc = GROUP_DOCS
            .iter()
            .find(|(n, _)| *n == g)
            .map_or("", |(_, d)| *d);
        write!(
            *h,
            "<h3 id=\"group-{}\">{}</h3><p>{}</p>\n<table><tr><th>name</th><th>vr</th><th>causality</th><th>variability</th><th>type</th><th>unit</th><th>start</th><th>min</th><th>max</th><th>description</th></tr>\n",
            slug(g),
            esc(g),
            esc(doc)
        )
        .unwrap();
        for v in vars.iter().filter(|v| v.group == g) {
            variable_row(h, v);
        }
        h.push_str("</table>\n");
    }
}

fn variable_row(h: &mut String, v: &VarInfo) {
    let unit = if v.display_unit.is_empty() {
        v.unit.to_string()
    } else {
        format!("{} [{}]", v.unit, v.display_unit)
    };
    // The outputs and calculated parameters have no start value (initial="calculated").
    let start = match v.start {
        Some(s) => shown(v, s),
        None => "calculated".to_string(),
    };
    writeln!(
        *h,
        "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
        esc(v.name),
        v.vr,
        causality(v.causality),
        variability(v.variability),
        type_name(v.ty),
        esc(&unit),
        esc(&start),
        esc(&shown(v, &bound(v, v.min))),
        esc(&shown(v, &bound(v, v.max))),
        esc(v.description)
    )
    .unwrap();
}

#[cfg(test)]
mod tests {
    use super::*;
    use quick_xml::events::Event as Xml;
    use std::collections::HashMap;

    /// The text of an entity reference of an XML document: one of XML's five or a
    /// character reference; any other entity fails the test (XML does not define it).
    fn entity(r: &quick_xml::events::BytesRef) -> String {
        if let Some(c) = r.resolve_char_ref().unwrap() {
            return c.to_string();
        }
        match &**r {
            "amp" => "&",
            "lt" => "<",
            "gt" => ">",
            "quot" => "\"",
            "apos" => "'",
            e => panic!("entity &{e}; is not XML's"),
        }
        .to_string()
    }

    /// Reads `doc` as XML (failing on anything that is not well-formed) and returns the text
    /// of the cells of every table row.
    fn xml_rows(doc: &str) -> Vec<Vec<String>> {
        let mut reader = quick_xml::Reader::from_str(doc);
        let (mut rows, mut depth) = (Vec::new(), 0i32);
        let mut cell: Option<String> = None;
        loop {
            match reader
                .read_event()
                .unwrap_or_else(|e| panic!("not XML at byte {}: {e}", reader.buffer_position()))
            {
                Xml::Start(t) => {
                    depth += 1;
                    match t.name().as_ref() {
                        "tr" => rows.push(Vec::new()),
                        "td" | "th" => cell = Some(String::new()),
                        _ => {}
                    }
                }
                Xml::End(t) => {
                    depth -= 1;
                    if matches!(t.name().as_ref(), "td" | "th") {
                        let c = cell.take().unwrap();
                        rows.last_mut().unwrap().push(c);
                    }
                }
                Xml::Text(t) => {
                    if let Some(c) = cell.as_mut() {
                        c.push_str(&t.xml10_content());
                    }
                }
                Xml::GeneralRef(r) => {
                    let text = entity(&r);
                    if let Some(c) = cell.as_mut() {
                        c.push_str(&text);
                    }
                }
                Xml::Eof => break,
                _ => {}
            }
        }
        assert_eq!(depth, 0, "unclosed elements");
        rows
    }

    /// The attributes of every ScalarVariable of a modelDescription.xml, with those of its
    /// type element (and the type's name as "type").
    fn xml_variables(xml: &str) -> Vec<HashMap<String, String>> {
        let mut reader = quick_xml::Reader::from_str(xml);
        let mut vars: Vec<HashMap<String, String>> = Vec::new();
        let attrs = |t: &quick_xml::events::BytesStart, into: &mut HashMap<String, String>| {
            for a in t.attributes() {
                let a = a.unwrap();
                let k = a.key.as_ref().to_string();
                into.insert(
                    k,
                    a.normalized_value(quick_xml::XmlVersion::Implicit1_0)
                        .unwrap()
                        .into_owned(),
                );
            }
        };
        loop {
            match reader.read_event().unwrap() {
                Xml::Start(t) if t.name().as_ref() == "ScalarVariable" => {
                    let mut v = HashMap::new();
                    attrs(&t, &mut v);
                    vars.push(v);
                }
                Xml::Empty(t) if matches!(t.name().as_ref(), "Real" | "Integer" | "Boolean") => {
                    let v = vars.last_mut().unwrap();
                    v.insert("type".into(), t.name().as_ref().to_string());
                    attrs(&t, v);
                }
                Xml::Eof => break,
                _ => {}
            }
        }
        vars
    }

    #[test]
    fn every_page_is_xml_and_its_variable_table_is_the_model_description() {
        for e in rollerscrew::registry::FMUS {
            let id = e.model_identifier;
            let html = index_html(e, &[]);
            let rows: HashMap<String, Vec<String>> = xml_rows(&html)
                .into_iter()
                .filter(|r| r.len() == 10 && r[0] != "name")
                .map(|r| (r[0].clone(), r))
                .collect();
            let vars = xml_variables(e.model_description);
            assert_eq!(vars.len(), e.variables.len(), "{id}");
            for v in &vars {
                let get = |k: &str| v.get(k).cloned().unwrap_or_default();
                let name = get("name");
                let row = rows
                    .get(&name)
                    .unwrap_or_else(|| panic!("{id}: no row {name}"));
                let unit = match (get("unit"), get("displayUnit")) {
                    (u, d) if d.is_empty() => u,
                    (u, d) => format!("{u} [{d}]"),
                };
                let expected = [
                    get("valueReference"),
                    get("causality"),
                    get("variability"),
                    get("type"),
                    unit,
                ];
                assert_eq!(row[1..6], expected, "{id}: {name}");
                // start, min and max as the XML writes them, the display value after them.
                let start = v.get("start").cloned().unwrap_or("calculated".into());
                for (cell, x) in [
                    (&row[6], start),
                    (&row[7], get("min")),
                    (&row[8], get("max")),
                ] {
                    let (si, _) = cell.split_once(" (").unwrap_or((cell, ""));
                    assert_eq!(si, x, "{id}: {name}: {cell}");
                }
                assert_eq!(row[9], get("description"), "{id}: {name}");
            }
            assert_eq!(rows.len(), vars.len(), "{id}: a row of no variable");
        }
    }

    #[test]
    fn the_page_states_the_default_experiment_and_capabilities_of_the_model_description() {
        for e in rollerscrew::registry::FMUS {
            let (id, xml) = (e.model_identifier, e.model_description);
            let html = index_html(e, &[]);
            let attr = |k: &str| {
                let at = xml.find(&format!(" {k}=\"")).unwrap() + k.len() + 3;
                &xml[at..at + xml[at..].find('"').unwrap()]
            };
            let unit = if e.mechanism == "gear pair" {
                " (non-dimensional time tau)"
            } else {
                " s"
            };
            let line = format!(
                "start {}{unit}, stop {}{unit}, communication step {}{unit}.",
                attr("startTime"),
                attr("stopTime"),
                attr("stepSize")
            );
            assert!(html.contains(&line), "{id}: {line}");
            for (flag, words) in [
                ("canGetAndSetFMUstate", "FMU state get and set"),
                ("canSerializeFMUstate", "FMU state serialization"),
                (
                    "canHandleVariableCommunicationStepSize",
                    "variable communication step size",
                ),
            ] {
                assert_eq!(html.contains(words), attr(flag) == "true", "{id}: {flag}");
            }
            assert_eq!(
                html.contains("many instances per process"),
                attr("canBeInstantiatedOnlyOncePerProcess") == "false",
                "{id}"
            );
        }
    }

    #[test]
    fn an_fmu_without_prose_gets_the_generic_page() {
        let e = FmuEntry {
            model_identifier: "NoSuchFmu",
            ..rollerscrew::registry::FMUS[0]
        };
        let html = index_html(&e, &[]);
        assert!(html.contains("<h1>NoSuchFmu"));
        // The page of the FMU whose entry it copies, without the prose: only the sections
        // every page has.
        let own = index_html(&rollerscrew::registry::FMUS[0], &[]);
        assert!(own.matches("<h2 ").count() > 2, "the copied FMU has prose");
        assert_eq!(html.matches("<h2 ").count(), 2, "prose on a generic page");
        assert!(
            html.contains("<h2 id=\"default-experiment\">")
                && html.contains("<h2 id=\"variables\">")
        );
        assert!(
            !html.contains("<section"),
            "an included page on a generic page"
        );
        let rows = xml_rows(&html);
        assert_eq!(
            rows.iter()
                .filter(|r| r.len() == 10 && r[0] != "name")
                .count(),
            e.variables.len()
        );
    }

    fn renderer(assets: &[String]) -> Renderer<'_> {
        Renderer {
            dir: doc_dir(),
            included: vec!["references.md".into()],
            rendered: Vec::new(),
            assets,
        }
    }

    #[test]
    fn markdown_tables_lists_inline_html_and_links() {
        let h = renderer(&[]).render(
            "# T `c`\n\n| a | b |\n|---|---|\n| `x\\|y` | u<sub>s</sub> |\n\n- one\n  - two\n- three [refs](references.md#seeds), [all](references.md), [repo](../README.md), [web](https://example.org/a?b&c)\n",
            1,
        );
        assert!(h.contains("<h2 id=\"t-c\">T <code>c</code></h2>"), "{h}");
        assert!(
            h.contains("<th>a</th>") && h.contains("<td><code>x|y</code></td>"),
            "{h}"
        );
        assert!(h.contains("<td>u<sub>s</sub></td>"), "{h}");
        assert!(h.contains("<ul>\n<li>one\n<ul>\n<li>two</li>"), "{h}");
        assert!(h.contains("<a href=\"#seeds\">refs</a>"), "{h}");
        assert!(h.contains("<a href=\"#references\">all</a>"), "{h}");
        assert!(
            h.contains(", repo, "),
            "a link to a file not in the FMU keeps its text: {h}"
        );
        assert!(
            h.contains("<a href=\"https://example.org/a?b&amp;c\">web</a>"),
            "{h}"
        );
        xml_rows(&format!("<div>{h}</div>"));
    }

    #[test]
    fn raw_html_is_made_xml_and_comments_are_dropped() {
        let h = renderer(&[]).render(
            "<p class=\"eq\">a&nbsp;b<br>c &#124; d &lt; e</p>\n\n<!-- generated:begin x -->\n\
             text <!-- a note --> with <b>bold</b>, a <modelIdentifier> and x<br>y\n\
             <!-- generated:end x -->\n",
            1,
        );
        assert!(
            h.contains("<p class=\"eq\">a&#160;b<br/>c &#124; d &lt; e</p>"),
            "{h}"
        );
        assert!(!h.contains("<!--") && !h.contains("generated"), "{h}");
        assert!(
            h.contains("text  with <b>bold</b>, a &lt;modelIdentifier&gt; and x<br/>y"),
            "{h}"
        );
        xml_rows(&format!("<div>{h}</div>"));
    }

    #[test]
    fn an_include_is_rendered_in_place_once_and_images_only_if_packed() {
        let dir = doc_dir();
        let text =
            "# Top\n\nsee [the seeds](references.md#seeds)\n\n<!-- include references.md -->\n\n\
                    ![plot](x/Packed.png) ![gone](Absent.png)\n\n<!-- include references.md -->\n";
        let assets = ["Packed.png".to_string()];
        let mut r = Renderer {
            dir: dir.clone(),
            included: Vec::new(),
            rendered: Vec::new(),
            assets: &assets,
        };
        includes(text, &dir, &mut r.included);
        assert_eq!(r.included, ["references.md"]);
        let h = r.render(text, 1);
        assert_eq!(h.matches("<section id=\"references\">").count(), 1, "{h}");
        let (top, sec) = h.split_once("<section").unwrap();
        assert!(top.contains("<a href=\"#seeds\">the seeds</a>"), "{top}");
        assert!(
            sec.contains("<h2 id=\"references\">References</h2>"),
            "{sec}"
        );
        assert!(
            h.contains("<img src=\"Packed.png\" alt=\"plot\" style=\"max-width:100%\"/>"),
            "{h}"
        );
        assert!(!h.contains("Absent") && !h.contains("gone"), "{h}");
        xml_rows(&format!("<div>{h}</div>"));
    }
}

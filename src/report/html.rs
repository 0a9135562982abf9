//! The pieces every slipsim HTML page shares (issue #23): the header (title, date, version,
//! input and its SHA-256, seed, command line), the style, tables, inline plots with their
//! channel toggles and cursor read-out, and the small embedded script.
//!
//! Conventions: a page is one self-contained file. Its CSS and script are inline, its plots
//! inline SVG ([`super::plot::render_svg`], without the XML namespace attribute, which HTML5
//! does not need and which would be the page's only `http:` string); it holds no external
//! reference (`http(s):`, `//host`, `url(…)`, `@import`). On screen a plot with two or more
//! curves has one checkbox per curve (hiding it and its legend key) and a line that reads the
//! cursor's position off the axes (in the axes' units); printed, the checkboxes and the read-out
//! are hidden and every curve is shown. Text is escaped with [`esc`]. Numbers are formatted by
//! the callers, in the units their headers state.

use std::fmt::Write as _;

use super::plot::{PlotError, PlotSpec, Series, render_svg};

/// What a page says about where its results came from (the CLI fills it).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReportMeta {
    /// When the report was written, UTC, `YYYY-MM-DD hh:mm:ss UTC`.
    pub generated_utc: String,
    /// slipsim's version.
    pub version: String,
    /// The input file's name, or `embedded default`.
    pub input: String,
    /// SHA-256 of the input file's bytes (hex), `None` for the embedded default.
    pub input_sha256: Option<String>,
    /// The command line.
    pub command_line: String,
    /// The shaker and amplifier.
    pub shaker: String,
    /// Seed of the drive phases, where the page's results depend on one.
    pub seed: Option<u64>,
}

/// Escape text for HTML.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The pages' style: screen and print.
pub const CSS: &str = "body{font-family:sans-serif;max-width:1040px;margin:1.5em auto;padding:0 1em;color:#111}\
h1{font-size:1.5em;margin-bottom:.2em}h2{font-size:1.15em;border-bottom:1px solid #999;margin-top:1.6em}\
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #bbb;padding:2px 8px;text-align:left;font-size:.9em;vertical-align:top}\
th{background:#eee}td.n{text-align:right;font-variant-numeric:tabular-nums}\
.verdict{font-size:1.1em;padding:.6em 1em;border:2px solid #111;margin:1em 0}.aborted{border-style:dashed}\
svg.plot{width:100%;height:auto;display:block;margin:.5em 0}section,figure{break-inside:avoid;page-break-inside:avoid}\
figure{margin:.8em 0}figcaption{font-size:.9em;color:#333}\
.meta td{border:none;padding:1px 8px 1px 0}.none{font-style:italic}\
.toggles{font-size:.8em;color:#333}.toggles label{margin-right:1em;white-space:nowrap}\
.readout{font-size:.8em;color:#333;min-height:1.2em;font-variant-numeric:tabular-nums}\
.off{display:none}\
@media print{body{max-width:none;margin:0}@page{size:auto;margin:12mm}h2{break-after:avoid}\
.toggles,.readout{display:none}.off{display:inline}}";

/// The pages' script: channel toggles and the cursor read-out (see the module doc). It reads
/// the axes' mapping that [`super::plot`] writes on each plot's root `<svg>`. When it has run
/// to its end it sets `data-ready="1"` on `<html>`; opened with `#selftest` it also unticks the
/// first toggle and moves a synthetic cursor to the centre of the first plot's area, and
/// writes what happened (`hidden`: elements hidden, `readout`: the read-out's text) as JSON
/// into `data-selftest` (the browser test reads both from Chromium's `--dump-dom`).
pub const SCRIPT: &str = r#"(function(){
document.querySelectorAll('input.tog').forEach(function(b){
 b.addEventListener('change',function(){
  b.closest('figure').querySelectorAll('svg.plot .c'+b.dataset.k).forEach(function(e){
   e.classList.toggle('off',!b.checked);});});});
function val(lo,hi,lg,t){lo=+lo;hi=+hi;
 if(lg==='true'){lo=Math.log10(lo);hi=Math.log10(hi);return Math.pow(10,lo+t*(hi-lo));}
 return lo+t*(hi-lo);}
document.querySelectorAll('figure svg.plot').forEach(function(s){
 var o=s.closest('figure').querySelector('.readout'),d=s.dataset;
 if(!o||!d.area)return;
 var a=d.area.split(' ').map(Number),w=+s.getAttribute('width');
 s.addEventListener('mousemove',function(ev){
  var r=s.getBoundingClientRect(),k=w/r.width,px=(ev.clientX-r.left)*k,py=(ev.clientY-r.top)*k;
  if(px<a[0]||px>a[2]||py<a[1]||py>a[3]){o.textContent='\u00a0';return;}
  var x=val(d.xLo,d.xHi,d.xLog,(px-a[0])/(a[2]-a[0])),y=val(d.yLo,d.yHi,d.yLog,(a[3]-py)/(a[3]-a[1]));
  o.textContent='cursor: '+(d.xLabel||'x')+' '+x.toPrecision(4)+', '+(d.yLabel||'y')+' '+y.toPrecision(4);});
 s.addEventListener('mouseleave',function(){o.textContent='\u00a0';});});
if(location.hash==='#selftest'){
 var r={},b=document.querySelector('input.tog'),s=document.querySelector('figure svg.plot');
 if(b){b.checked=false;b.dispatchEvent(new Event('change'));r.hidden=document.querySelectorAll('svg.plot .off').length;}
 if(s&&s.dataset.area){
  var a=s.dataset.area.split(' ').map(Number),q=s.getBoundingClientRect(),k=q.width/(+s.getAttribute('width'));
  s.dispatchEvent(new MouseEvent('mousemove',{clientX:q.left+(a[0]+a[2])/2*k,clientY:q.top+(a[1]+a[3])/2*k}));
  r.readout=s.closest('figure').querySelector('.readout').textContent;}
 document.documentElement.setAttribute('data-selftest',JSON.stringify(r));}
document.documentElement.setAttribute('data-ready','1');
})();"#;

/// The page's opening: doctype, `<title>`, style, the `<h1>` and the header table, with
/// `extra` rows (name, value) after the standard ones.
pub fn page_start(title: &str, meta: &ReportMeta, extra: &[(&str, String)]) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title><style>{CSS}</style></head><body>\n<h1>{}</h1>\n<table class=\"meta\">",
        esc(title),
        esc(title)
    );
    let row = |h: &mut String, k: &str, v: &str| {
        let _ = write!(h, "<tr><td>{k}</td><td>{}</td></tr>", esc(v));
    };
    row(&mut h, "written", &meta.generated_utc);
    row(&mut h, "slipsim", &meta.version);
    row(&mut h, "input", &meta.input);
    row(
        &mut h,
        "input SHA-256",
        meta.input_sha256
            .as_deref()
            .unwrap_or("(embedded default, no file)"),
    );
    if let Some(s) = meta.seed {
        row(&mut h, "seed", &s.to_string());
    }
    for (k, v) in extra {
        row(&mut h, k, v);
    }
    row(&mut h, "command", &meta.command_line);
    h.push_str("</table>\n");
    h
}

/// The page's end: the script, then the closing tags.
pub fn page_end() -> String {
    format!("<script>{SCRIPT}</script>\n</body></html>\n")
}

/// A table: header cells, then rows of cells (already escaped HTML); a cell starting with
/// `\u{1}` is right-aligned as a number (the marker is dropped).
pub fn table(head: &[&str], rows: &[Vec<String>]) -> String {
    let mut h = String::from("<table><tr>");
    for c in head {
        let _ = write!(h, "<th>{c}</th>");
    }
    h.push_str("</tr>");
    for r in rows {
        h.push_str("<tr>");
        for c in r {
            match c.strip_prefix('\u{1}') {
                Some(n) => {
                    let _ = write!(h, "<td class=n>{n}</td>");
                }
                None => {
                    let _ = write!(h, "<td>{c}</td>");
                }
            }
        }
        h.push_str("</tr>");
    }
    h.push_str("</table>");
    h
}

/// A number cell for [`table`].
pub fn num(s: impl std::fmt::Display) -> String {
    format!("\u{1}{s}")
}

/// A plot as a `<figure>`: the inline SVG, a toggle per curve when there are two or more, the
/// cursor read-out, and `caption` (escaped) if not empty.
///
/// # Errors
/// A plot that cannot be rendered ([`PlotError`]).
pub fn figure(spec: &PlotSpec, series: &[Series], caption: &str) -> Result<String, PlotError> {
    let svg = render_svg(spec, series)?;
    let svg = svg.replace(" xmlns=\"http://www.w3.org/2000/svg\"", "");
    let svg = svg.split_once("<svg").map_or(svg.clone(), |(_, rest)| {
        format!("<svg class=\"plot\"{rest}")
    });
    // The curves as drawn (plot order), from their hover titles.
    let labels: Vec<&str> = svg
        .split("<polyline class=\"curve ")
        .skip(1)
        .filter_map(|s| s.split("<title>").nth(1)?.split("</title>").next())
        .collect();
    let mut h = String::from("<figure>");
    h.push_str(&svg);
    if labels.len() >= 2 {
        h.push_str("<div class=\"toggles\">show: ");
        for (k, l) in labels.iter().enumerate() {
            // The labels are already escaped for XML, which is valid HTML text.
            let _ = write!(
                h,
                "<label><input type=\"checkbox\" class=\"tog\" data-k=\"{k}\" checked> {l}</label>"
            );
        }
        h.push_str("</div>");
    }
    h.push_str("<div class=\"readout\">&nbsp;</div>");
    if !caption.is_empty() {
        let _ = write!(h, "<figcaption>{}</figcaption>", esc(caption));
    }
    h.push_str("</figure>\n");
    Ok(h)
}

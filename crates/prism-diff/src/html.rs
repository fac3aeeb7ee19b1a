//! `report.html`: one self-contained page (pictures as `data:` URIs, no
//! network) with a table of students and their totals and a table of every
//! cell: thumbnails of reference, submission and ꟻLIP heatmap, the numbers,
//! pass or fail with its reason, and the attribution. A click on a column
//! heading sorts its table.
//!
//! Each reference thumbnail is stored once and put into its cells by a few
//! lines of script, as is the submission of a student whose image equals
//! the reference exactly: a class's report would otherwise hold every
//! reference hundreds of times.

use crate::grade::{number, Cell, Grades, Outcome};
use crate::report::{percent, psnr};
use std::fmt::Write;

/// The page.
pub fn report(g: &Grades) -> String {
    let mut out = String::with_capacity(1 << 20);
    out.push_str(HEAD);
    let passed = g
        .cells
        .iter()
        .filter(|c| c.outcome == Outcome::Pass)
        .count();
    let _ = writeln!(
        out,
        "<h1>prism grade</h1>\n<p>{} students, {} scenes: {} of {} images pass.</p>",
        g.students.len(),
        g.references.len(),
        passed,
        g.cells.len()
    );

    out.push_str("<h2>Scenes</h2>\n<table class=\"sortable\" id=\"scenes\"><thead><tr>");
    out.push_str("<th>scene</th><th>file</th><th>size</th><th>tolerance</th><th>min within</th><th>points</th><th>passed</th><th>reference</th></tr></thead><tbody>\n");
    for (i, r) in g.references.iter().enumerate() {
        let s = &r.scene;
        let n_pass = g
            .cells
            .iter()
            .filter(|c| c.scene == s.name && c.outcome == Outcome::Pass)
            .count();
        let _ = writeln!(
            out,
            "<tr><td>{}</td><td>{}</td><td>{}×{}</td><td data-v=\"{}\">{}</td><td data-v=\"{}\">{}</td><td data-v=\"{}\">{}</td><td data-v=\"{n_pass}\">{n_pass} of {}</td><td><img alt=\"reference {}\" data-ref=\"{i}\"></td></tr>",
            esc(&s.name),
            esc(&s.file.display().to_string()),
            r.picture.width,
            r.picture.height,
            s.tolerance,
            s.tolerance,
            s.min_within,
            percent(s.min_within),
            s.points,
            number(s.points),
            g.students.len(),
            esc(&s.name),
        );
    }
    out.push_str("</tbody></table>\n");

    out.push_str("<h2>Students</h2>\n<table class=\"sortable\" id=\"students\"><thead><tr><th>student</th><th>points</th>");
    for r in &g.references {
        let _ = write!(out, "<th>{}</th>", esc(&r.scene.name));
    }
    out.push_str("</tr></thead><tbody>\n");
    for s in &g.students {
        let (p, m) = g.total(s);
        let _ = write!(
            out,
            "<tr><td>{}</td><td data-v=\"{p}\">{} / {}</td>",
            esc(s),
            number(p),
            number(m)
        );
        for c in g.cells.iter().filter(|c| &c.student == s) {
            let ok = c.outcome == Outcome::Pass;
            let _ = write!(
                out,
                "<td class=\"{}\" data-v=\"{}\" title=\"{}\">{}</td>",
                if ok { "pass" } else { "fail" },
                u8::from(ok),
                esc(c.reason.as_deref().unwrap_or("pass")),
                if ok { "✓" } else { "✗" }
            );
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</tbody></table>\n");

    out.push_str("<h2>Images</h2>\n");
    if g.cells
        .iter()
        .any(|c| c.metrics.as_ref().is_some_and(|m| m.flip.is_none()))
    {
        out.push_str(NOT_COMPUTED_LEGEND);
    }
    out.push_str("<table class=\"sortable\" id=\"cells\"><thead><tr>");
    for h in [
        "student",
        "scene",
        "result",
        "points",
        "within",
        "mean",
        "max",
        "PSNR dB",
        "SSIM",
        "FLIP",
        "reason",
        "attribution",
        "reference",
        "submission",
        "heatmap",
    ] {
        let _ = write!(out, "<th>{h}</th>");
    }
    out.push_str("</tr></thead><tbody>\n");
    for c in &g.cells {
        let r = g
            .references
            .iter()
            .position(|r| r.scene.name == c.scene)
            .unwrap_or(0);
        cell_row(&mut out, c, r);
    }
    out.push_str("</tbody></table>\n<script>\nconst REF = [");
    for r in &g.references {
        let _ = write!(out, "\"{}\",", r.thumbnail);
    }
    out.push_str("];\n");
    out.push_str(SCRIPT);
    out.push_str("</script>\n</body>\n</html>\n");
    out
}

fn cell_row(out: &mut String, c: &Cell, reference: usize) {
    let ok = c.outcome == Outcome::Pass;
    let _ = write!(
        out,
        "<tr class=\"{}\"><td>{}</td><td>{}</td><td>{}</td><td data-v=\"{}\">{} / {}</td>",
        if ok { "pass" } else { "fail" },
        esc(&c.student),
        esc(&c.scene),
        c.outcome.label(),
        c.points,
        number(c.points),
        number(c.max_points)
    );
    match &c.metrics {
        Some(m) => {
            let o = &m.overall;
            // Infinite PSNR sorts above every finite one.
            let p = if o.psnr.is_finite() { o.psnr } else { 1e9 };
            let _ = write!(
                out,
                "<td data-v=\"{}\">{}</td><td data-v=\"{}\">{:.3}</td><td data-v=\"{}\">{}</td><td data-v=\"{p}\">{}</td><td data-v=\"{}\">{:.4}</td>{}",
                o.within,
                percent(o.within),
                o.mean,
                o.mean,
                o.max,
                o.max,
                psnr(o.psnr),
                o.ssim,
                o.ssim,
                match m.flip {
                    Some(f) => format!("<td data-v=\"{f}\">{f:.4}</td>"),
                    // Not computed sorts below every computed value.
                    None => format!("<td class=\"none\" data-v=\"-1\" title=\"{NOT_COMPUTED_TITLE}\">—</td>"),
                }
            );
        }
        // Uncompared cells sort below every compared one.
        None => out.push_str(
            "<td data-v=\"-1\">–</td><td data-v=\"1e9\">–</td><td data-v=\"256\">–</td><td data-v=\"-1\">–</td><td data-v=\"-2\">–</td><td data-v=\"2\">–</td>",
        ),
    }
    let _ = write!(
        out,
        "<td>{}</td><td>{}</td><td><img alt=\"reference\" data-ref=\"{reference}\"></td>",
        esc(c.reason.as_deref().unwrap_or("")),
        esc(c.attribution.as_deref().unwrap_or("")),
    );
    let t = &c.thumbnails;
    match (&t.submission, t.identical) {
        (Some(uri), _) => {
            let _ = write!(out, "<td><img alt=\"submission\" src=\"{uri}\"></td>");
        }
        (None, true) => {
            let _ = write!(
                out,
                "<td><img alt=\"submission (equals the reference)\" data-ref=\"{reference}\"></td>"
            );
        }
        (None, false) => out.push_str("<td class=\"none\">no image</td>"),
    }
    match (&t.heatmap, t.identical) {
        (Some(uri), _) => {
            let _ = writeln!(out, "<td><img alt=\"heatmap\" src=\"{uri}\"></td></tr>");
        }
        (None, true) => out.push_str("<td class=\"none\">identical</td></tr>\n"),
        (None, false) if c.metrics.as_ref().is_some_and(|m| m.flip.is_none()) => {
            let _ = writeln!(
                out,
                "<td class=\"none\" title=\"{NOT_COMPUTED_TITLE}\">—</td></tr>"
            );
        }
        (None, false) => out.push_str("<td class=\"none\">–</td></tr>\n"),
    }
}

/// The tooltip of a FLIP or heatmap cell left empty.
const NOT_COMPUTED_TITLE: &str =
    "not computed: the image passes; prism grade --flip all computes FLIP for every image";

/// The line above the images' table when some FLIP values were not computed.
const NOT_COMPUTED_LEGEND: &str = "<p id=\"flip-legend\">— in FLIP and heatmap: <b>not computed</b>. The image passes, and ꟻLIP (the costliest number, which does not decide a grade) is computed only for images that fail; <code>prism grade --flip all</code> computes it for every image.</p>\n";

/// Text for HTML, attributes included.
fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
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

const HEAD: &str = r#"<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>prism grade</title>
<style>
body { font: 14px/1.4 system-ui, sans-serif; margin: 1.5em; color: #222; }
table { border-collapse: collapse; margin-bottom: 2em; }
th, td { border: 1px solid #ccc; padding: 3px 6px; text-align: left; vertical-align: middle; }
td:nth-child(n+4):nth-child(-n+10) { white-space: nowrap; }
th { background: #eee; cursor: pointer; user-select: none; white-space: nowrap; }
th[aria-sort="ascending"]::after { content: " ▲"; }
th[aria-sort="descending"]::after { content: " ▼"; }
td.pass, tr.pass td:nth-child(3) { color: #0a6b1f; font-weight: bold; }
td.fail, tr.fail td:nth-child(3) { color: #b00020; font-weight: bold; }
td.none { color: #888; }
img { display: block; max-width: 160px; max-height: 120px; image-rendering: pixelated; }
</style>
</head>
<body>
"#;

/// Fills the shared thumbnails and sorts a table by the clicked column
/// (numbers by their `data-v`, text otherwise; a second click reverses).
const SCRIPT: &str = r#"for (const img of document.querySelectorAll("img[data-ref]")) {
  img.src = REF[Number(img.dataset.ref)];
}
for (const table of document.querySelectorAll("table.sortable")) {
  const heads = table.tHead.rows[0].cells;
  for (let i = 0; i < heads.length; i++) {
    heads[i].addEventListener("click", () => {
      const up = heads[i].getAttribute("aria-sort") !== "ascending";
      for (const h of heads) h.removeAttribute("aria-sort");
      heads[i].setAttribute("aria-sort", up ? "ascending" : "descending");
      const key = (row) => {
        const c = row.cells[i];
        const v = c.dataset.v;
        return v !== undefined ? Number(v) : c.textContent;
      };
      const body = table.tBodies[0];
      const rows = Array.from(body.rows);
      rows.sort((a, b) => {
        const x = key(a), y = key(b);
        const d = typeof x === "number" && typeof y === "number" ? x - y : String(x).localeCompare(String(y));
        return up ? d : -d;
      });
      for (const r of rows) body.appendChild(r);
    });
  }
}
"#;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped() {
        assert_eq!(
            esc("<a href=\"x\">&'"),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;"
        );
    }
}

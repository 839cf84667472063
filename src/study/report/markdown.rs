//! The report's text: Markdown (`report.md`) and the same as a self-contained HTML page
//! (`report.html`).

use super::{describe, quantile, Cases};
use std::fmt::Write as _;

/// The report in Markdown: the cases per controller, the parameters ranked by influence, the
/// best and the worst case, the failed cases and the `figures` (title, file stem).
pub(super) fn markdown(cases: &Cases, figures: &[(String, String)]) -> String {
    let (study, total_cases, response) = (&cases.study, cases.total_cases, cases.response);
    let (all, ok, failed) = (cases.all, &cases.ok, &cases.failed);
    let (controllers, ranking) = (&cases.controllers, &cases.ranking);
    let (best, worst) = (cases.best, cases.worst);
    let mut md = String::new();
    let _ = writeln!(md, "# Study `{study}`\n");
    let _ = writeln!(
        md,
        "{} of {total_cases} cases stored, {} failed. Response: `{response}` (mm, after the last cycle).\n",
        all.len(),
        failed.len()
    );
    let _ = writeln!(md, "## Per controller\n");
    let _ = writeln!(md, "| controller | cases | mean | median | p90 | max |");
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    for c in controllers {
        let mut v: Vec<f64> = ok
            .iter()
            .filter(|r| r.controller.as_deref() == Some(c.as_str()))
            .filter_map(|r| r.metrics.get(response))
            .collect();
        v.sort_by(f64::total_cmp);
        let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
        let _ = writeln!(
            md,
            "| {} | {} | {mean:.3} | {:.3} | {:.3} | {:.3} |",
            c.to_uppercase(),
            v.len(),
            quantile(&v, 0.5),
            quantile(&v, 0.9),
            v.last().copied().unwrap_or(f64::NAN)
        );
    }
    let _ = writeln!(md, "\n## Parameters ranked by influence\n");
    let _ = writeln!(md, "η²: share of the response's variance explained by the parameter's groups; range: max − min of the group means.\n");
    let _ = writeln!(
        md,
        "| rank | parameter | η² | range of group means (mm) | group means (n) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|");
    for (k, inf) in ranking.iter().enumerate() {
        let gs: Vec<String> = inf
            .groups
            .iter()
            .map(|(l, n, m)| format!("{l}: {m:.3} ({n})"))
            .collect();
        let _ = writeln!(
            md,
            "| {} | `{}` | {:.3} | {:.3} | {} |",
            k + 1,
            inf.key,
            inf.eta_squared,
            inf.effect_range,
            gs.join("; ")
        );
    }
    let _ = writeln!(md, "\n## Best and worst\n");
    for (label, row) in [("best", best), ("worst", worst)] {
        if let Some(r) = row {
            let _ = writeln!(
                md,
                "- **{label}**: case {} — {} → {response} {:.3} mm, supports line {:.3} mm, pull max error {:.2} mm",
                r.id,
                describe(r),
                r.metrics.get(response).unwrap_or(f64::NAN),
                r.metrics.get("supports_lsq_max_mm").unwrap_or(f64::NAN),
                r.metrics.get("pull_max_error_mm").unwrap_or(f64::NAN),
            );
        }
    }
    if !failed.is_empty() {
        let _ = writeln!(md, "\n## Failed cases\n");
        for r in failed {
            let _ = writeln!(
                md,
                "- case {} ({}): {}",
                r.id,
                describe(r),
                r.error.as_deref().unwrap_or("unstable")
            );
        }
    }
    let _ = writeln!(md, "\n## Plots\n");
    for (title, stem) in figures {
        let _ = writeln!(
            md,
            "### {title}\n\n![{title}]({stem}.png)\n\n([SVG]({stem}.svg))\n"
        );
    }
    md
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn inline(s: &str) -> String {
    // `code` and **bold**, on escaped text
    let mut out = String::new();
    let mut code = false;
    for (k, part) in escape(s).split('`').enumerate() {
        if k > 0 {
            out.push_str(if code { "</code>" } else { "<code>" });
            code = !code;
        }
        let mut bold = false;
        for (j, p) in part.split("**").enumerate() {
            if j > 0 {
                out.push_str(if bold { "</b>" } else { "<b>" });
                bold = !bold;
            }
            out.push_str(p);
        }
    }
    out
}

/// The report's Markdown as a self-contained HTML page (headings, lists, tables, images).
pub(super) fn markdown_to_html(title: &str, md: &str) -> String {
    let mut h = format!(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>Study {}</title>\n<style>\
         body{{font-family:sans-serif;max-width:1000px;margin:2em auto;line-height:1.4}}\
         table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:3px 8px}}\
         img{{max-width:100%}}</style></head><body>\n",
        escape(title)
    );
    let mut in_table = false;
    let mut in_list = false;
    for line in md.lines() {
        let t = line.trim();
        if in_table && !t.starts_with('|') {
            h.push_str("</table>\n");
            in_table = false;
        }
        if in_list && !t.starts_with("- ") {
            h.push_str("</ul>\n");
            in_list = false;
        }
        if let Some(x) = t.strip_prefix("### ") {
            let _ = writeln!(h, "<h3>{}</h3>", inline(x));
        } else if let Some(x) = t.strip_prefix("## ") {
            let _ = writeln!(h, "<h2>{}</h2>", inline(x));
        } else if let Some(x) = t.strip_prefix("# ") {
            let _ = writeln!(h, "<h1>{}</h1>", inline(x));
        } else if t.starts_with('|') {
            if t.starts_with("|---") {
                continue;
            }
            let tag = if in_table { "td" } else { "th" };
            if !in_table {
                h.push_str("<table>\n");
                in_table = true;
            }
            let cells: Vec<String> = t
                .trim_matches('|')
                .split('|')
                .map(|c| format!("<{tag}>{}</{tag}>", inline(c.trim())))
                .collect();
            let _ = writeln!(h, "<tr>{}</tr>", cells.concat());
        } else if let Some(x) = t.strip_prefix("- ") {
            if !in_list {
                h.push_str("<ul>\n");
                in_list = true;
            }
            let _ = writeln!(h, "<li>{}</li>", inline(x));
        } else if let Some(rest) = t.strip_prefix("![") {
            if let Some((alt, src)) = rest.split_once("](") {
                let src = src.trim_end_matches(')');
                let _ = writeln!(
                    h,
                    "<p><img src=\"{}\" alt=\"{}\"></p>",
                    escape(src),
                    escape(alt)
                );
            }
        } else if t.starts_with("([SVG](") {
            let src = t.trim_start_matches("([SVG](").trim_end_matches("))");
            let _ = writeln!(h, "<p><a href=\"{}\">SVG</a></p>", escape(src));
        } else if !t.is_empty() {
            let _ = writeln!(h, "<p>{}</p>", inline(t));
        }
    }
    if in_table {
        h.push_str("</table>\n");
    }
    if in_list {
        h.push_str("</ul>\n");
    }
    h.push_str("</body></html>\n");
    h
}

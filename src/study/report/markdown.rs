//! The report's text: Markdown (`report.md`) and the same as a self-contained HTML page
//! (`report.html`, rendered by pulldown-cmark).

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

/// The report's Markdown as a self-contained HTML page: CommonMark with tables, rendered by
/// pulldown-cmark, in a page with a small style sheet.
pub(super) fn markdown_to_html(title: &str, md: &str) -> String {
    use pulldown_cmark::{html, Event, Options, Parser};
    let mut escaped_title = String::new();
    html::push_html(
        &mut escaped_title,
        std::iter::once(Event::Text(title.into())),
    );
    let mut h = format!(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>Study {escaped_title}</title>\n<style>\
         body{{font-family:sans-serif;max-width:1000px;margin:2em auto;line-height:1.4}}\
         table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:3px 8px}}\
         img{{max-width:100%}}</style></head><body>\n"
    );
    html::push_html(&mut h, Parser::new_ext(md, Options::ENABLE_TABLES));
    h.push_str("</body></html>\n");
    h
}

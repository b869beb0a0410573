//! report.html: the summary, the metrics table and every plot inline as SVG, in one file
//! with no external assets and no JavaScript; each plot's caption links to its SVG and PNG
//! files beside it.

use super::Plot;
use rio_eval::Metrics;
use std::fmt::Write;

/// Escapes `&`, `<`, `>` and `"`.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// A metric value as shown in the table: numbers with 4 decimals, `null` as "–".
pub fn format_value(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Null => "–".into(),
        serde_json::Value::Number(n) => match (n.as_u64(), n.as_i64(), n.as_f64()) {
            (Some(u), _, _) => u.to_string(),
            (_, Some(i), _) => i.to_string(),
            (_, _, Some(f)) => format!("{f:.4}"),
            _ => n.to_string(),
        },
        serde_json::Value::Array(a) => a.iter().map(format_value).collect::<Vec<_>>().join(", "),
        serde_json::Value::Object(o) => {
            o.iter().map(|(k, v)| format!("{k} {}", format_value(v))).collect::<Vec<_>>().join(" · ")
        }
        other => other.to_string(),
    }
}

fn metrics_table(m: &Metrics) -> String {
    let mut s = String::from("<table>\n<tr><th>metric</th><th>value</th></tr>\n");
    if let Ok(serde_json::Value::Object(map)) = serde_json::to_value(m) {
        for (k, v) in &map {
            let _ = writeln!(s, "<tr><td>{}</td><td>{}</td></tr>", escape(k), escape(&format_value(v)));
        }
    }
    s.push_str("</table>\n");
    s
}

/// The whole page.
pub fn report_html(summary: &str, metrics: Option<&Metrics>, plots: &[Plot]) -> String {
    let mut s = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>rio run report</title>\n<style>\n\
         body { font-family: sans-serif; margin: 2em auto; max-width: 960px; color: #222; }\n\
         pre { background: #f6f6f6; padding: 1em; overflow-x: auto; font-size: 13px; }\n\
         table { border-collapse: collapse; font-size: 14px; }\n\
         td, th { border: 1px solid #ccc; padding: 3px 10px; text-align: left; }\n\
         td:last-child { text-align: right; font-family: monospace; }\n\
         figure { margin: 1.5em 0; } svg { max-width: 100%; height: auto; }\n\
         </style>\n</head>\n<body>\n<h1>rio run report</h1>\n",
    );
    s.push_str("<h2>Contents</h2>\n<ul>\n<li><a href=\"#summary\">Summary</a></li>\n");
    if metrics.is_some() {
        s.push_str("<li><a href=\"#metrics\">Metrics</a></li>\n");
    }
    for p in plots {
        let _ = writeln!(s, "<li><a href=\"#{}\">{}</a></li>", escape(p.stem()), escape(&p.title));
    }
    s.push_str("</ul>\n");
    let _ = write!(s, "<h2 id=\"summary\">Summary</h2>\n<pre>{}</pre>\n", escape(summary));
    match metrics {
        Some(m) => {
            s.push_str(
                "<h2 id=\"metrics\">Metrics against ground truth</h2>\n<p>Definitions: docs/evaluation.md.</p>\n",
            );
            s.push_str(&metrics_table(m));
        }
        None => s.push_str("<p>No ground truth: no metrics, no error or NEES plots.</p>\n"),
    }
    for p in plots {
        let _ = write!(
            s,
            "<figure id=\"{}\">\n<h2>{}</h2>\n{}\n<figcaption><a href=\"{file}\">{file}</a> · \
             <a href=\"{png}\">{png}</a></figcaption>\n</figure>\n",
            escape(p.stem()),
            escape(&p.title),
            p.svg.trim_start_matches(|c: char| c != '<').trim(),
            file = escape(p.file),
            png = escape(&p.png_file()),
        );
    }
    s.push_str("</body>\n</html>\n");
    s
}

//! The report's HTML: static tables written here, the plots' data as JSON
//! for assets/report.js, uPlot's script and style inlined.

use std::fmt::Write as _;

use super::{dim_of, ModeAt, ReportData};
use crate::display::{choices, DisplayUnit};

const UPLOT_JS: &str = include_str!("../../assets/uPlot.iife.min.js");
const UPLOT_CSS: &str = include_str!("../../assets/uPlot.min.css");
const UPLOT_LICENSE: &str = include_str!("../../assets/uPlot.LICENSE");
const REPORT_JS: &str = include_str!("../../assets/report.js");
const REPORT_CSS: &str = include_str!("../../assets/report.css");

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Text safe inside `<script>`: no `</script>` or `<!--` can end it early.
fn script_safe(s: &str) -> String {
    s.replace("</", "<\\/").replace("<!--", "<\\!--")
}

fn num(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e5 || v.abs() < 1e-3 {
        format!("{v:.4e}")
    } else {
        let s = format!("{v:.6}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

fn check_section(d: &ReportData) -> String {
    let i = &d.dae.info;
    let rows = [
        ("components", i.components),
        ("raw equations", i.raw_equations),
        ("aliases eliminated", i.aliases_eliminated),
        ("states", i.states),
        ("algebraic unknowns", i.algebraics),
        ("equations", i.equations),
        ("event conditions", i.events),
        ("Jacobian non-zeros", i.jacobian_nonzeros),
    ];
    let mut s = String::from("<section id=\"check\"><h2>Check</h2><p class=\"ok\">The model loads, flattens and balances (index 1).</p><table class=\"small\">");
    for (k, v) in rows {
        let _ = write!(s, "<tr><th>{k}</th><td>{v}</td></tr>");
    }
    s.push_str("</table></section>\n");
    s
}

fn parameters_section(d: &ReportData) -> String {
    let mut s = String::from(
        "<section id=\"parameters\"><h2>Parameters</h2><table class=\"params\"><thead><tr><th>name</th><th>as written</th><th>SI value</th><th>unit</th></tr></thead><tbody>",
    );
    let si = |name: &str| -> (String, String) {
        let t = &d.dae.params;
        match t.by_name.get(name) {
            Some(&i) => (
                num(d.dae.p[i as usize]),
                t.dims
                    .get(i as usize)
                    .copied()
                    .flatten()
                    .map(|u| u.si_name())
                    .unwrap_or_default(),
            ),
            None => (String::new(), String::new()),
        }
    };
    for (name, v) in &d.model.parameters {
        let (value, unit) = si(name);
        let _ = write!(
            s,
            "<tr><td>{}</td><td>{}</td><td>{value}</td><td>{}</td></tr>",
            esc(name),
            esc(&v.value.to_string()),
            esc(&unit)
        );
    }
    s.push_str("</tbody></table>\n<details><summary>component parameters</summary><table class=\"params\"><thead><tr><th>name</th><th>as written</th><th>SI value</th><th>unit</th></tr></thead><tbody>");
    for (cname, inst) in &d.model.components {
        for (pname, v) in &inst.params {
            let full = format!("{cname}.{pname}");
            let (value, unit) = si(&full);
            let _ = write!(
                s,
                "<tr><td>{}</td><td>{}</td><td>{value}</td><td>{}</td></tr>",
                esc(&full),
                esc(&v.value.to_string()),
                esc(&unit)
            );
        }
    }
    s.push_str("</tbody></table></details></section>\n");
    s
}

fn modes_section(ms: &[kirchhoff_analysis::Mode], at: Option<f64>) -> String {
    let place = match at {
        Some(t) => format!("at t = {} s of the transient", num(t)),
        None => "at the static equilibrium".into(),
    };
    let mut s = format!(
        "<section id=\"modes\"><h2>Modes {place}</h2><table class=\"modes\"><thead><tr><th>#</th><th>frequency [Hz]</th><th>damping ratio ζ</th><th>Re λ [1/s]</th><th>Im λ [rad/s]</th><th>stable</th><th>participation (where the mode lives)</th></tr></thead><tbody>"
    );
    for m in ms {
        let mut top: Vec<_> = m
            .participation
            .iter()
            .filter(|(_, v)| *v > 0.05)
            .map(|(c, v)| format!("{} {:.0} %", esc(c), 100.0 * v))
            .collect();
        top.truncate(3);
        let _ = write!(
            s,
            "<tr class=\"{}\"><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            if m.stable { "stable" } else { "unstable" },
            m.index,
            num(m.freq_hz),
            num(m.damping_ratio + 0.0),
            num(m.re),
            num(m.im),
            if m.stable { "yes" } else { "NO" },
            top.join(", ")
        );
    }
    s.push_str("</tbody></table></section>\n");
    s
}

fn units_json(list: &[DisplayUnit]) -> serde_json::Value {
    serde_json::Value::Array(
        list.iter()
            .map(|u| serde_json::json!({"name": u.name, "factor": u.factor}))
            .collect(),
    )
}

/// The plots' data for report.js.
fn data_json(d: &ReportData) -> serde_json::Value {
    let mut out = serde_json::json!({"model": d.model.name});
    if let Some(r) = &d.transient {
        let vars: Vec<serde_json::Value> = r
            .names
            .iter()
            .zip(&r.columns)
            .map(|(n, c)| {
                let dim = dim_of(d.dae, n);
                let mut list = choices(dim);
                // the --units entry was validated in gather; SI if it is absent
                let chosen = d
                    .units
                    .for_var(n, dim)
                    .unwrap_or_else(|_| DisplayUnit::si(dim));
                let at = match list.iter().position(|u| u.name == chosen.name) {
                    Some(k) => k,
                    None => {
                        list.push(chosen);
                        list.len() - 1
                    }
                };
                serde_json::json!({"name": n, "dim": dim.si_name(), "units": units_json(&list),
                    "unit": at, "values": c})
            })
            .collect();
        out["transient"] = serde_json::json!({"time": r.time, "vars": vars, "panels": d.panels});
    }
    if let Some(sw) = &d.sweep {
        let mut indices: Vec<usize> = sw.modes.iter().flatten().map(|m| m.0).collect();
        indices.sort_unstable();
        indices.dedup();
        let series: Vec<serde_json::Value> = indices
            .iter()
            .map(|&k| {
                let pick = |f: &dyn Fn(&ModeAt) -> serde_json::Value| {
                    sw.modes
                        .iter()
                        .map(|pt| pt.iter().find(|m| m.0 == k).map(f).unwrap_or(serde_json::Value::Null))
                        .collect::<Vec<_>>()
                };
                serde_json::json!({"index": k, "freq": pick(&|m| serde_json::json!(m.1)),
                    "zeta": pick(&|m| serde_json::json!(m.2)), "stable": pick(&|m| serde_json::json!(m.3))})
            })
            .collect();
        out["sweep"] = serde_json::json!({"label": sw.label, "values": sw.values, "series": series,
            "failures": sw.failures});
    }
    out
}

/// The whole page.
pub fn html(d: &ReportData, expand: bool) -> String {
    let diagram = crate::diagram::scene(d.model, expand).to_svg();
    let mut s = String::new();
    let title = esc(&d.model.name);
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{title} — Kirchhoff report</title>\
         <link rel=\"icon\" href=\"data:,\"><meta name=\"viewport\" content=\"width=device-width\">\
         <style>{UPLOT_CSS}\n{REPORT_CSS}</style></head><body>\n<header><h1>{title}</h1>"
    );
    if let Some(desc) = &d.model.description {
        let _ = write!(s, "<p class=\"description\">{}</p>", esc(desc));
    }
    s.push_str("<nav><a href=\"#diagram\">diagram</a> <a href=\"#check\">check</a> <a href=\"#parameters\">parameters</a>");
    if d.transient.is_some() {
        s.push_str(" <a href=\"#results\">time plots</a>");
    }
    if d.modes.is_some() {
        s.push_str(" <a href=\"#modes\">modes</a>");
    }
    if d.sweep.is_some() {
        s.push_str(" <a href=\"#sweep\">sweep</a>");
    }
    s.push_str("</nav></header>\n<main>\n");
    let _ = writeln!(
        s,
        "<section id=\"diagram\"><h2>Diagram</h2><div class=\"diagram\">{diagram}</div></section>"
    );
    s.push_str(&check_section(d));
    s.push_str(&parameters_section(d));
    if let Some(r) = &d.transient {
        let _ = writeln!(
            s,
            "<section id=\"results\"><h2>Transient</h2><p class=\"help\">{} rows to t = {} s ({} solver steps). \
             Drag to zoom in time, double-click to zoom out, wheel to zoom, Shift+drag to pan; \
             the legend shows the values under the cursor (click a name to hide its curve). \
             Units apply to every plot.</p><div id=\"unit-bar\"></div><div id=\"plots\"></div></section>",
            r.time.len(),
            num(r.time.last().copied().unwrap_or(0.0)),
            r.stats.steps
        );
    }
    if let Some(ms) = &d.modes {
        s.push_str(&modes_section(ms, d.modes_at));
    }
    if let Some(sw) = &d.sweep {
        let _ = writeln!(
            s,
            "<section id=\"sweep\"><h2>Sweep of {}</h2><p class=\"help\">Modes at each point's equilibrium{}; unstable points are ringed in red.</p><div id=\"sweep-plots\"></div></section>",
            esc(&sw.label),
            if sw.failures > 0 {
                format!(" ({} points failed and are left out)", sw.failures)
            } else {
                String::new()
            }
        );
    }
    let _ = writeln!(
        s,
        "</main><footer>Written by kirchhoff {}. Plots drawn with uPlot (MIT licence, below).<details><summary>uPlot licence</summary><pre>{}</pre></details></footer>",
        env!("CARGO_PKG_VERSION"),
        esc(UPLOT_LICENSE)
    );
    let _ = write!(
        s,
        "<script>{}</script>\n<script id=\"report-data\" type=\"application/json\">{}</script>\n<script>{}</script>\n</body></html>\n",
        script_safe(UPLOT_JS),
        script_safe(&data_json(d).to_string()),
        script_safe(REPORT_JS)
    );
    s
}

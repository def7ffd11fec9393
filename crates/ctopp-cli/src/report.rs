//! `report.html`: one self-contained page (plotly.js inline, no network) with the run's
//! summary, each limit's worst ratio per joint, interactive plots and a 3-D view of the robot
//! moving along its path.
//!
//! The page records in `<body data-…>` whether every figure rendered (`data-rendered`), any
//! script error (`data-errors`), and, opened as `report.html#selftest`, how many pixels the 3-D
//! view drew (`data-robot-pixels`; `data-mesh-pixels` in the meshes' default blue) and whether
//! moving the time slider moved the robot (`data-slider`) and its meshes (`data-mesh-slider`,
//! with `data-meshes` the count of mesh traces): the headless-browser test reads them.

use std::io::Write;

use anyhow::Result;
use ctopp::{Problem, Solution, Trajectory};
use serde_json::Value;

use crate::report_figures::{self, Figure};
use crate::robot_view;
use crate::units::{self, Quantity};

/// Samples the report's curves carry at most (the page stays a few MB).
pub const MAX_REPORT_SAMPLES: usize = 1500;

/// What the page shows: the run and its `summary.json` as a JSON value.
pub struct ReportInput<'a> {
    pub problem: &'a Problem,
    pub solution: &'a Solution,
    /// The sampled trajectory (thinned to [`MAX_REPORT_SAMPLES`] here).
    pub trajectory: &'a Trajectory,
    pub summary: &'a Value,
}

/// The page's stylesheet.
const STYLE: &str = "body{font-family:system-ui,sans-serif;margin:0 auto;max-width:1200px;padding:0 16px;color:#222}
h1{font-size:1.5em}h2{font-size:1.2em;margin-top:1.6em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;margin:8px 0}td,th{border:1px solid #ccc;padding:3px 8px;text-align:left}
th{background:#f2f2f2}td.num{text-align:right;font-variant-numeric:tabular-nums}
td.hot{background:#ffe3b3}td.over{background:#ffc2c2}.note{color:#555;font-size:.9em}
.warn{color:#8a4b00}.fig{margin:4px 0 12px}";

/// The page's script: draws every figure, then records what rendered (see the module doc).
const SCRIPT: &str = r#"
(function () {
  const body = document.body, errors = [];
  const note = (m) => { errors.push(String(m)); body.dataset.errors = errors.join(' | '); };
  window.addEventListener('error', (e) => note(e.message));
  window.addEventListener('unhandledrejection', (e) => note(e.reason));
  const consoleError = console.error;
  console.error = function (...a) { note(a.join(' ')); consoleError.apply(console, a); };
  const figures = JSON.parse(document.getElementById('ctopp-figures').textContent);
  const drawn = figures.map((f) => Plotly.newPlot(f.id, f.figure).then(() => {
    body.dataset.rendered = String(Number(body.dataset.rendered || 0) + 1);
  }));
  const robotX = (gd) => JSON.stringify(gd.data[1].x) + JSON.stringify(gd.data[1].y);
  const meshes = (gd) => gd.data.filter((t) => t.type === 'mesh3d');
  const meshX = (gd) => JSON.stringify(meshes(gd).map((t) => [t.x, t.y]));
  // Presses the slider's rail at 70 % and waits (up to 10 s) for the robot trace to change.
  function moveSlider(gd) {
    const rail = gd.querySelector('.slider-rail-touch-rect') || gd.querySelector('.slider-rail-rect');
    if (!rail) { body.dataset.slider = 'no slider'; return Promise.resolve(); }
    const box = rail.getBoundingClientRect();
    const at = { bubbles: true, clientX: box.left + 0.7 * box.width, clientY: box.top + box.height / 2 };
    const before = robotX(gd), meshBefore = meshX(gd);
    body.dataset.meshes = String(meshes(gd).length);
    rail.dispatchEvent(new MouseEvent('mousedown', at));
    gd.dispatchEvent(new MouseEvent('mouseup', at));
    return new Promise((done) => {
      let tries = 0;
      const check = () => {
        if (robotX(gd) !== before) {
          body.dataset.slider = 'moved';
          body.dataset.meshSlider = meshX(gd) !== meshBefore ? 'moved' : 'did not move';
          done(); return;
        }
        if (++tries > 100) { body.dataset.slider = 'did not move'; done(); return; }
        setTimeout(check, 100);
      };
      check();
    });
  }
  // The 3-D view's own pixels (WebGL), counted by colour: the tool path is orange, the links dark.
  async function robotPixels(gd) {
    const size = 400;
    const url = await Plotly.toImage(gd, { format: 'png', width: size, height: size });
    const img = new Image();
    await new Promise((ok, fail) => { img.onload = ok; img.onerror = fail; img.src = url; });
    const c = document.createElement('canvas');
    c.width = size; c.height = size;
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0);
    const px = g.getImageData(0, 0, size, size).data;
    let orange = 0, dark = 0, blue = 0;
    for (let i = 0; i < px.length; i += 4) {
      const [r, gr, b] = [px[i], px[i + 1], px[i + 2]];
      if (r > 200 && gr > 80 && gr < 170 && b < 90) orange++;
      if (r < 90 && gr < 90 && b < 90) dark++;
      if (b > 120 && b > r + 50) blue++;
    }
    body.dataset.robotPixels = 'orange ' + orange + ' dark ' + dark;
    body.dataset.meshPixels = String(blue);
  }
  Promise.all(drawn).then(() => {
    body.dataset.figures = String(figures.length);
    const gd = document.getElementById('robot-view');
    if (location.hash === '#selftest' && gd) {
      moveSlider(gd).then(() => robotPixels(gd)).then(() => { body.dataset.selftest = 'done'; }, note);
    }
  }, note);
})();
"#;

/// Writes the page into `w`.
pub fn write_report(w: &mut dyn Write, input: &ReportInput<'_>) -> Result<()> {
    let figures = figures(input);
    let data: Vec<Value> = figures
        .iter()
        .map(|f| {
            Ok(serde_json::json!({
                "id": f.id,
                "figure": serde_json::from_str::<Value>(&f.plot.to_json())?,
            }))
        })
        .collect::<Result<_>>()?;
    // `</` inside a string would close the script element early.
    let json = serde_json::to_string(&data)?.replace("</", "<\\/");
    let sources = plotly::Plot::offline_js_sources();
    write!(
        w,
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>ctopp report</title>\n<style>{STYLE}</style>\n{}\n</head><body data-rendered=\"0\">\n",
        plotly_script(&sources)
    )?;
    write_summary(w, input)?;
    write_ratio_table(w, input)?;
    for f in &figures {
        writeln!(w, "<h2>{}</h2>", escape(&f.title))?;
        if let Some(note) = &f.note {
            writeln!(w, "<p class=\"note\">{}</p>", escape(note))?;
        }
        writeln!(w, "<div id=\"{}\" class=\"fig\"></div>", f.id)?;
    }
    write!(
        w,
        "<script type=\"application/json\" id=\"ctopp-figures\">{json}</script>\n<script>{SCRIPT}</script>\n</body></html>\n"
    )?;
    Ok(())
}

/// plotly.js itself, inline: the first `<script>` of plotly's offline sources (the one after
/// it is MathJax, which the page does not use).
fn plotly_script(all: &str) -> &str {
    match all.find("</script>") {
        Some(end) => &all[..end + "</script>".len()],
        None => all,
    }
}

/// Every figure, the 3-D view first.
fn figures(input: &ReportInput<'_>) -> Vec<Figure> {
    let tr = input.trajectory;
    let joints = input.problem.robot.joints();
    let mut all = Vec::new();
    all.extend(robot_view::robot_figure(input.problem, tr));
    all.extend(report_figures::joint_figures(&joints, tr));
    all.extend(report_figures::torque_figures(input.problem, &joints, tr));
    all.extend(report_figures::third_order_figures(
        input.problem,
        &joints,
        tr,
    ));
    all.push(report_figures::phase_figure(input.solution, tr));
    all.extend(report_figures::tool_figures(input.problem, tr));
    all
}

/// Escapes text for HTML.
pub fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn number(v: &Value, key: &str) -> Option<f64> {
    v.get(key).and_then(Value::as_f64)
}

fn text(v: &Value, key: &str) -> String {
    v.get(key)
        .and_then(Value::as_str)
        .map(escape)
        .unwrap_or_default()
}

/// The summary: duration, status and certificate, solver and why, grid and refinement.
fn write_summary(w: &mut dyn Write, input: &ReportInput<'_>) -> Result<()> {
    let s = input.summary;
    let row =
        |w: &mut dyn Write, k: &str, v: String| writeln!(w, "<tr><th>{k}</th><td>{v}</td></tr>");
    writeln!(w, "<h1>ctopp: time-optimal trajectory</h1><table>")?;
    let duration = number(s, "duration").unwrap_or(f64::NAN);
    row(w, "duration", format!("{duration:.6} s"))?;
    let gap = s
        .pointer("/certificate/relative_gap")
        .and_then(Value::as_f64)
        .map(|g| format!("; certified duality gap {g:.1e} (the optimum is at most this fraction below the duration)"))
        .unwrap_or_else(|| "; no certificate".into());
    row(w, "status", format!("{}{gap}", text(s, "status")))?;
    row(
        w,
        "solver",
        format!(
            "{} ({} iterations, solve {:.2} ms): {}",
            text(s, "solver"),
            number(s, "iterations").unwrap_or(0.0),
            number(s, "solve_time_ms").unwrap_or(f64::NAN),
            text(s, "solver_reason")
        ),
    )?;
    row(
        w,
        "samples",
        format!(
            "{} at {} Hz",
            number(s, "samples").unwrap_or(0.0),
            number(s, "rate_hz").unwrap_or(f64::NAN)
        ),
    )?;
    match s.get("guarantee").filter(|g| !g.is_null()) {
        Some(g) => {
            let how = if g.get("tightened").and_then(Value::as_bool) == Some(true) {
                "rows tightened after the refinement budget ran out"
            } else {
                "by refinement, no row tightened"
            };
            row(
                w,
                "grid",
                format!(
                    "{} → {} points, {} re-solve(s), {} end-point rows",
                    number(g, "initial_grid_points").unwrap_or(0.0),
                    number(g, "grid_points").unwrap_or(0.0),
                    number(g, "rounds").unwrap_or(0.0),
                    number(g, "end_point_rows").unwrap_or(0.0)
                ),
            )?;
            row(
                w,
                "limits",
                format!(
                    "hold on the samples and both sides of every grid point within {} % ({how})",
                    number(g, "tolerance").unwrap_or(f64::NAN) * 100.0
                ),
            )?;
            if let Some(worst) = g.get("worst").filter(|x| !x.is_null()) {
                row(
                    w,
                    "largest",
                    format!(
                        "{} {} at {:.4} of its limit (s = {:.4})",
                        text(worst, "name"),
                        text(worst, "limit"),
                        number(worst, "ratio").unwrap_or(f64::NAN),
                        number(worst, "s").unwrap_or(f64::NAN)
                    ),
                )?;
            }
        }
        None => {
            row(
                w,
                "grid",
                format!("{} points", number(s, "grid_points").unwrap_or(0.0)),
            )?;
            row(
                w,
                "limits",
                "plain grid solution (--plain): limits hold at the grid, not necessarily between"
                    .into(),
            )?;
        }
    }
    if let Some(third) = s.get("third_order").filter(|x| !x.is_null()) {
        write_third_order(w, third, duration)?;
    }
    writeln!(w, "</table>")?;
    for warning in s
        .get("warnings")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
    {
        let message = warning.as_str().map(escape).unwrap_or_default();
        writeln!(w, "<p class=\"warn\">warning: {message}</p>")?;
    }
    Ok(())
}

/// The largest entry of the array at `key` (NaN when absent or empty).
fn largest(v: &Value, key: &str) -> f64 {
    v.pointer(key)
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
        .filter_map(Value::as_f64)
        .fold(f64::NAN, f64::max)
}

/// The third-order rows (formulation §8): SCP iterates, the cost of the jerk and torque-rate
/// limits over the second-order optimum, and the finite differences' largest use of the limits.
fn write_third_order(w: &mut dyn Write, third: &Value, duration: f64) -> Result<()> {
    let row =
        |w: &mut dyn Write, k: &str, v: String| writeln!(w, "<tr><th>{k}</th><td>{v}</td></tr>");
    row(
        w,
        "third order",
        format!(
            "{} SCP iterates ({}; {})",
            number(third, "iterations").unwrap_or(0.0),
            if third.get("converged").and_then(Value::as_bool) == Some(true) {
                "converged"
            } else {
                "not converged"
            },
            text(third, "stop")
        ),
    )?;
    let second = number(third, "second_order_duration").unwrap_or(f64::NAN);
    row(
        w,
        "cost of jerk limits",
        format!(
            "{duration:.6} s against {second:.6} s without jerk or torque-rate limits (+{:.2} %)",
            (duration / second - 1.0) * 100.0
        ),
    )?;
    row(
        w,
        "largest third-order use",
        format!(
            "jerk {:.4}, torque rate {:.4} of their limits (NaN: not set)",
            largest(third, "/jerk_ratio"),
            largest(third, "/torque_rate_ratio")
        ),
    )?;
    row(
        w,
        "finite differences",
        format!(
            "backward differences of the samples use at most {:.4} of the velocity, {:.4} of the acceleration, {:.4} of the jerk limits",
            largest(third, "/differences/velocity"),
            largest(third, "/differences/acceleration"),
            largest(third, "/differences/jerk")
        ),
    )?;
    Ok(())
}

/// Each limit's largest `value/limit` over the samples, per joint (or for the tool), with the
/// limits themselves and where they came from.
fn write_ratio_table(w: &mut dyn Write, input: &ReportInput<'_>) -> Result<()> {
    let s = input.summary;
    let joints = input.problem.robot.joints();
    writeln!(
        w,
        "<h2>Limits: largest value / limit over the sampled trajectory</h2><table><tr><th>limit</th>"
    )?;
    for j in &joints {
        write!(w, "<th>{}</th>", escape(&j.name))?;
    }
    writeln!(w, "<th>from</th></tr>")?;
    let sources = s.pointer("/limits/sources");
    let tolerance = s
        .pointer("/guarantee/tolerance")
        .and_then(Value::as_f64)
        .unwrap_or(0.0);
    for (kind, values) in s
        .get("max_ratio")
        .and_then(Value::as_object)
        .into_iter()
        .flatten()
    {
        write!(w, "<tr><th>{}</th>", escape(kind))?;
        let values = values.as_array().cloned().unwrap_or_default();
        let tool = values.len() == 1 && joints.len() > 1;
        for v in &values {
            let r = v.as_f64().unwrap_or(f64::NAN);
            let class = if r > 1.0 + tolerance {
                "num over"
            } else if r > 0.98 {
                "num hot"
            } else {
                "num"
            };
            let span = if tool {
                format!(" colspan=\"{}\"", joints.len())
            } else {
                String::new()
            };
            write!(w, "<td class=\"{class}\"{span}>{r:.4}</td>")?;
        }
        let from = sources
            .and_then(|x| x.get(kind))
            .and_then(Value::as_str)
            .map(escape)
            .unwrap_or_default();
        writeln!(w, "<td>{from}</td></tr>")?;
    }
    let l = &input.problem.limits;
    // a robot without dynamics has no torque limits (empty ranges)
    if l.torque_min.len() == joints.len() && l.torque_max.len() == joints.len() {
        write!(w, "<tr><th>torque limits</th>")?;
        for (i, j) in joints.iter().enumerate() {
            let unit = units::unit(j.kind, Quantity::Effort);
            write!(
                w,
                "<td class=\"num\">{} … {} {unit}</td>",
                units::tick(l.torque_min[i], 3),
                units::tick(l.torque_max[i], 3)
            )?;
        }
        writeln!(w, "<td></td></tr>")?;
    }
    writeln!(w, "</table>")?;
    writeln!(
        w,
        "<p class=\"note\">1 means at the limit; the guaranteed mode allows up to 1 + its tolerance ({} %). Shaded: above 0.98; red: above 1 + tolerance.</p>",
        tolerance * 100.0
    )?;
    Ok(())
}

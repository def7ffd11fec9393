//! The report's interactive 2-D figures (plotly): joint motion, torques against their limits,
//! the phase plane, the tool's motion and the jerk and torque rates, each a [`plotly::Plot`] with zoom and hover.

use ctopp::model::robot::JointInfo;
use ctopp::{JointSeries, Problem, Solution, Trajectory};
use plotly::common::{DashType, Line, Mode, Title};
use plotly::layout::{Axis, Legend, Margin};
use plotly::{Layout, Plot, Scatter};

use crate::plots::PALETTE;
use crate::units::{self, Quantity};

/// One titled figure of the page, and the element id it is drawn into.
pub struct Figure {
    pub id: String,
    pub title: String,
    /// One line under the title (what the figure leaves out and why), if any.
    pub note: Option<String>,
    pub plot: Plot,
}

/// Colour `i` of the palette as `#rrggbb`.
pub fn colour(i: usize) -> String {
    let (r, g, b) = PALETTE[i % PALETTE.len()];
    format!("#{r:02x}{g:02x}{b:02x}")
}

/// The limits' colour (dashed lines): a dark red no curve uses.
pub const LIMIT_COLOUR: &str = "#b00020";

/// `v` to 6 significant digits: the page's numbers stay short (a plot needs no more).
pub fn short(v: f64) -> f64 {
    if !v.is_finite() || v == 0.0 {
        return v;
    }
    format!("{v:.5e}").parse().unwrap_or(v)
}

fn shortened(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| short(*x)).collect()
}

/// A solid curve in palette colour `i`.
fn curve(name: &str, x: &[f64], y: &[f64], i: usize) -> Box<Scatter<f64, f64>> {
    Scatter::new(shortened(x), shortened(y))
        .name(name)
        .mode(Mode::Lines)
        .line(Line::new().color(colour(i)).width(2.0))
}

/// A dashed limit line at `v` over `[x0, x1]`.
fn limit(name: &str, (x0, x1): (f64, f64), v: f64, legend: bool) -> Box<Scatter<f64, f64>> {
    Scatter::new(vec![short(x0), short(x1)], vec![short(v), short(v)])
        .name(name)
        .mode(Mode::Lines)
        .show_legend(legend)
        .legend_group(name)
        .line(
            Line::new()
                .color(LIMIT_COLOUR)
                .dash(DashType::Dash)
                .width(1.5),
        )
}

/// A layout with axis titles, the legend to the right of the data, and room for it.
fn layout(x: &str, y: &str) -> Layout {
    Layout::new()
        .height(320)
        .margin(Margin::new().left(70).right(20).top(30).bottom(50))
        .x_axis(Axis::new().title(Title::with_text(x)).zero_line(false))
        .y_axis(Axis::new().title(Title::with_text(y)))
        .legend(Legend::new().x(1.02).y(1.0))
}

fn figure(id: &str, title: &str, plot: Plot) -> Figure {
    Figure {
        id: id.to_string(),
        title: title.to_string(),
        note: None,
        plot,
    }
}

/// Positions, velocities and accelerations of every joint against time.
pub fn joint_figures(joints: &[JointInfo], tr: &Trajectory) -> Vec<Figure> {
    let one = |id: &str, title: &str, q: Quantity, values: &JointSeries| {
        let mixed = units::axis_unit(joints, q).contains(" or ");
        let mut plot = Plot::new();
        for (i, j) in joints.iter().enumerate() {
            let name = if mixed {
                units::labelled(j, q)
            } else {
                j.name.clone()
            };
            plot.add_trace(curve(&name, &tr.t, &values.joint(i), i));
        }
        plot.set_layout(layout("time (s)", &units::axis_unit(joints, q)));
        figure(id, title, plot)
    };
    vec![
        one("joints-q", "Joint positions q", Quantity::Position, &tr.q),
        one(
            "joints-qd",
            "Joint velocities q̇",
            Quantity::Velocity,
            &tr.qd,
        ),
        one(
            "joints-qdd",
            "Joint accelerations q̈",
            Quantity::Acceleration,
            &tr.qdd,
        ),
    ]
}

/// Each joint's torque (or force) with its two limits, one figure per joint.
pub fn torque_figures(problem: &Problem, joints: &[JointInfo], tr: &Trajectory) -> Vec<Figure> {
    if !problem.robot.has_dynamics() {
        return Vec::new(); // a kinematic robot has no torques to show
    }
    let span = (0.0, tr.t.last().copied().unwrap_or(0.0));
    let l = &problem.limits;
    joints
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let unit = units::unit(j.kind, Quantity::Effort);
            let mut plot = Plot::new();
            plot.add_trace(curve(&j.name, &tr.t, &tr.tau.joint(i), i));
            plot.add_trace(limit("limits", span, l.torque_max[i], true));
            plot.add_trace(limit("limits", span, l.torque_min[i], false));
            plot.set_layout(layout("time (s)", unit));
            let what = if unit == "N" { "Force" } else { "Torque" };
            figure(
                &format!("torque-{i}"),
                &format!("{what} of {}", j.name),
                plot,
            )
        })
        .collect()
}

/// The phase plane `ṡ(s)`: the sampled trajectory (thick, under), the grid points (markers,
/// over), and the speed caps of the velocity limits and of the torque limits.
pub fn phase_figure(solution: &Solution, tr: &Trajectory) -> Figure {
    let p = solution.profile();
    let speeds = p.speeds();
    let top = speeds.iter().copied().fold(0.0, f64::max).max(1e-9) * 1.5;
    let mut plot = Plot::new();
    plot.add_trace(
        Scatter::new(shortened(&tr.s), shortened(&tr.sd))
            .name("ṡ(s), sampled trajectory")
            .mode(Mode::Lines)
            .line(Line::new().color(colour(0)).width(4.0)),
    );
    let (s, sd) = thin_pairs(p.s(), &speeds, 2000);
    plot.add_trace(
        Scatter::new(shortened(&s), shortened(&sd))
            .name("ṡ at the grid points")
            .mode(Mode::Markers)
            .marker(plotly::common::Marker::new().size(4).color(colour(1))),
    );
    let cap = |b: &[f64]| b.iter().map(|b| b.sqrt().min(top)).collect::<Vec<_>>();
    let bound = solution.constraints().b_max();
    if bound.iter().any(|b| b.is_finite()) {
        let (s, v) = thin_pairs(p.s(), &cap(bound), 2000);
        plot.add_trace(
            Scatter::new(shortened(&s), shortened(&v))
                .name(crate::plots::cap_label(solution.constraints()))
                .mode(Mode::Lines)
                .line(Line::new().color(LIMIT_COLOUR).dash(DashType::Dash)),
        );
    }
    let curve_speeds = cap(&solution.constraints().max_speed_curve());
    let (s, v) = thin_pairs(&solution.samples().s_mid, &curve_speeds, 2000);
    plot.add_trace(
        Scatter::new(shortened(&s), shortened(&v))
            .name(format!(
                "largest speed the {} limits allow (shown up to {:.3})",
                crate::plots::row_kinds(solution.constraints()),
                top
            ))
            .mode(Mode::Lines)
            .line(Line::new().color(colour(3)).dash(DashType::Dot)),
    );
    plot.set_layout(layout("path parameter s", "ṡ (1/s)"));
    figure("phase", "Phase plane", plot)
}

/// At most `max` of the pairs `(x, y)`, evenly spread, the last kept.
fn thin_pairs(x: &[f64], y: &[f64], max: usize) -> (Vec<f64>, Vec<f64>) {
    let n = x.len().min(y.len());
    if n <= max {
        return (x[..n].to_vec(), y[..n].to_vec());
    }
    let stride = n.div_ceil(max);
    let mut keep: Vec<usize> = (0..n).step_by(stride).collect();
    if keep.last() != Some(&(n - 1)) {
        keep.push(n - 1);
    }
    (
        keep.iter().map(|&k| x[k]).collect(),
        keep.iter().map(|&k| y[k]).collect(),
    )
}

/// A tool-motion curve: its name, its limit's name and value, and how to read it.
type ToolRow = (
    &'static str,
    &'static str,
    Option<f64>,
    fn(&ctopp::outcome::tool_motion::ToolRecord) -> f64,
);

/// The tool position and speed against time (with the speed limit when one is set), for robots
/// with tool kinematics.
pub fn tool_figures(problem: &Problem, tr: &Trajectory) -> Vec<Figure> {
    let Some(tool) = ctopp::outcome::tool_motion::tool_samples(problem, tr) else {
        return Vec::new();
    };
    let mut position = Plot::new();
    for (i, axis) in ["x", "y", "z"].iter().enumerate() {
        let v: Vec<f64> = tool.iter().map(|r| r.position[i]).collect();
        position.add_trace(curve(axis, &tr.t, &v, i));
    }
    position.set_layout(layout("time (s)", "m"));
    let span = (0.0, tr.t.last().copied().unwrap_or(0.0));
    let limits = &problem.limits.tool;
    let mut motion = Plot::new();
    let rows: [ToolRow; 3] = [
        ("speed ‖ṗ‖ (m/s)", "speed limit", limits.speed, |r| {
            r.speed
        }),
        (
            "angular speed ‖ω‖ (rad/s)",
            "angular speed limit",
            limits.angular_speed,
            |r| r.angular_speed,
        ),
        (
            "acceleration ‖p̈‖ (m/s²)",
            "acceleration limit",
            limits.acceleration,
            |r| r.acceleration,
        ),
    ];
    for (i, (name, limit_name, lim, pick)) in rows.into_iter().enumerate() {
        let v: Vec<f64> = tool.iter().map(pick).collect();
        motion.add_trace(curve(name, &tr.t, &v, i));
        if let Some(v) = lim {
            motion.add_trace(limit(limit_name, span, v, true));
        }
    }
    motion.set_layout(layout("time (s)", "m/s, rad/s, m/s²"));
    vec![
        figure("tool-position", "Tool position", position),
        figure("tool-motion", "Tool speed and acceleration", motion),
    ]
}

/// A third-order quantity of every joint against time with its limits `±Lᵢ` dashed in the
/// joint's colour when set; `None` when a value is not finite (a torque rate without dynamics).
fn rate_figure(
    (id, title): (&str, &str),
    joints: &[JointInfo],
    tr: &Trajectory,
    values: &JointSeries,
    (limits, q): (Option<&[f64]>, Quantity),
) -> Option<Figure> {
    let mixed = units::axis_unit(joints, q).contains(" or ");
    let span = (0.0, tr.t.last().copied().unwrap_or(0.0));
    let mut plot = Plot::new();
    for (i, j) in joints.iter().enumerate() {
        let v = values.joint(i);
        if v.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let name = if mixed {
            units::labelled(j, q)
        } else {
            j.name.clone()
        };
        plot.add_trace(curve(&name, &tr.t, &v, i));
        if let Some(l) = limits.and_then(|l| l.get(i)) {
            for (k, v) in [*l, -*l].into_iter().enumerate() {
                let name = format!("±limit of {}", j.name);
                let line = Line::new().color(colour(i)).dash(DashType::Dash).width(1.0);
                plot.add_trace(
                    Scatter::new(vec![short(span.0), short(span.1)], vec![short(v), short(v)])
                        .name(&name)
                        .mode(Mode::Lines)
                        .show_legend(k == 0)
                        .legend_group(&name)
                        .line(line),
                );
            }
        }
    }
    plot.set_layout(layout("time (s)", &units::axis_unit(joints, q)));
    Some(figure(id, title, plot))
}

/// The joint jerks `q⃛(t)` (with the jerk limits when set), and the torque rates `τ̇(t)` when
/// torque-rate limits are set.
pub fn third_order_figures(
    problem: &Problem,
    joints: &[JointInfo],
    tr: &Trajectory,
) -> Vec<Figure> {
    let l = &problem.limits;
    let title = crate::plots::jerk_title("Joint jerks d³q/dt³", l);
    let jerk = rate_figure(
        ("joints-qddd", &title),
        joints,
        tr,
        &tr.qddd,
        (l.jerk.as_deref(), Quantity::Jerk),
    );
    let rates = l.torque_rate.as_deref().and_then(|r| {
        rate_figure(
            ("torque-rates", "Torque rates τ̇"),
            joints,
            tr,
            &tr.tau_rate,
            (Some(r), Quantity::EffortRate),
        )
    });
    jerk.into_iter().chain(rates).collect()
}

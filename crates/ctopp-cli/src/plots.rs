//! Plots of a solution, as SVG and PNG: joint motion, torques against their limits, tool pose,
//! and the phase plane `ṡ(s)` with the velocity-limit curve (the thesis's figures).

use std::path::Path;

use anyhow::{anyhow, Result};
use ctopp::outcome::simulate::{Controller, SimulationReport};
use ctopp::{JointSeries, Problem, Solution, Trajectory};
use plotters::coord::ranged1d::Ranged;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::units::{self, Quantity};

const SIZE_PER_PANEL: (u32, u32) = (1100, 260);

/// Curve colours, distinct and dark enough on white (Tableau 10 without its red, which the
/// limits use); shared with the report.
pub const PALETTE: &[(u8, u8, u8)] = &[
    (0x1f, 0x77, 0xb4),
    (0xff, 0x7f, 0x0e),
    (0x2c, 0xa0, 0x2c),
    (0x94, 0x67, 0xbd),
    (0x8c, 0x56, 0x4b),
    (0xe3, 0x77, 0xc2),
    (0x17, 0xbe, 0xcf),
    (0x7f, 0x7f, 0x7f),
    (0xbc, 0xbd, 0x22),
];

/// Width of the legend column right of each panel's data area.
const LEGEND_WIDTH: u32 = 250;
/// The limits' colour (dashed): a dark red no curve uses.
const LIMIT_RGB: (u8, u8, u8) = (0xb0, 0x00, 0x20);

/// How a series is drawn.
#[derive(Clone, Copy, PartialEq)]
enum Style {
    /// A solid line in the n-th palette colour.
    Line(usize),
    /// A wide, light line in the n-th palette colour, drawn first so that a curve on the
    /// same values stays visible over it.
    Under(usize),
    /// A dotted line in the n-th palette colour.
    Dotted(usize),
    /// A dashed dark-red line (a limit).
    Limit,
}

struct Series {
    label: String,
    x: Vec<f64>,
    y: Vec<f64>,
    style: Style,
    /// Values above this are drawn at it and marked ▲ (with a legend line saying so).
    clip: Option<f64>,
}

impl Series {
    fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, style: Style) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            style,
            clip: None,
        }
    }

    /// Whether any value is above the clip level.
    fn is_clipped(&self) -> bool {
        self.clip.is_some_and(|top| self.y.iter().any(|v| *v > top))
    }

    /// The drawn values: clipped at the clip level.
    fn shown(&self) -> Vec<f64> {
        match self.clip {
            Some(top) => self.y.iter().map(|v| v.min(top)).collect(),
            None => self.y.clone(),
        }
    }
}

fn rgb((r, g, b): (u8, u8, u8)) -> RGBColor {
    RGBColor(r, g, b)
}

fn palette(i: usize) -> RGBColor {
    rgb(PALETTE[i % PALETTE.len()])
}

struct Panel {
    title: String,
    x_label: &'static str,
    y_label: String,
    series: Vec<Series>,
    /// Logarithmic y axis (for errors spanning decades).
    log_y: bool,
}

/// Writes every figure as `NAME.svg` and `NAME.png` into `dir`; returns the file names.
pub fn write_all(
    dir: &Path,
    problem: &Problem,
    solution: &Solution,
    tr: &Trajectory,
    simulations: &[SimulationReport],
) -> Result<Vec<String>> {
    let mut figures = vec![("joints", joint_panels(problem, tr))];
    if problem.robot.has_dynamics() {
        // a robot without dynamics knows no torques: no torque figure rather than NaN curves
        figures.push(("torques", torque_panels(problem, tr)));
        if let Some(rates) = problem.limits.torque_rate.as_deref() {
            let joints = problem.robot.joints();
            let title = "torque rates τ̇";
            let panel = rate_panel(
                title,
                &joints,
                &tr.t,
                &tr.tau_rate,
                Some(rates),
                Quantity::EffortRate,
            );
            figures.extend(panel.map(|p| ("torque_rates", vec![p])));
        }
    }
    figures.push(("phase", vec![phase_panel(solution, tr)]));
    if let Some(panels) = tool_panels(problem, tr) {
        figures.push(("tool", panels));
    }
    if !simulations.is_empty() {
        figures.push(("tracking", tracking_panels(simulations)));
    }
    let raster = Rasterizer::new();
    let mut names = Vec::new();
    for (name, panels) in figures {
        let size = (SIZE_PER_PANEL.0, SIZE_PER_PANEL.1 * panels.len() as u32);
        let mut svg = String::new();
        draw(
            SVGBackend::with_string(&mut svg, size).into_drawing_area(),
            &panels,
        )?;
        std::fs::write(dir.join(format!("{name}.svg")), &svg)?;
        std::fs::write(dir.join(format!("{name}.png")), raster.png(&svg, size)?)?;
        names.push(format!("{name}.svg"));
        names.push(format!("{name}.png"));
    }
    Ok(names)
}

/// PNGs are the SVGs rasterized by resvg (plotters' own bitmap text drops glyph parts left of
/// the pen, such as the hook of `j` and combining dots).
struct Rasterizer {
    options: resvg::usvg::Options<'static>,
}

impl Rasterizer {
    fn new() -> Self {
        let mut options = resvg::usvg::Options::default();
        let fonts = options.fontdb_mut();
        fonts.load_system_fonts();
        let family = fonts
            .faces()
            .find_map(|f| f.families.first().map(|(name, _)| name.clone()))
            .unwrap_or_else(|| "DejaVu Sans".into());
        if fonts
            .faces()
            .any(|f| f.families.iter().any(|(n, _)| n == "DejaVu Sans"))
        {
            fonts.set_sans_serif_family("DejaVu Sans");
        } else {
            fonts.set_sans_serif_family(family.clone());
        }
        options.font_family = family;
        Rasterizer { options }
    }

    fn png(&self, svg: &str, (w, h): (u32, u32)) -> Result<Vec<u8>> {
        let tree = resvg::usvg::Tree::from_str(svg, &self.options)
            .map_err(|e| anyhow!("rasterizing a plot: {e}"))?;
        let mut pixmap = resvg::tiny_skia::Pixmap::new(w, h)
            .ok_or_else(|| anyhow!("rasterizing a plot: empty size {w}×{h}"))?;
        pixmap.fill(resvg::tiny_skia::Color::WHITE);
        resvg::render(
            &tree,
            resvg::tiny_skia::Transform::default(),
            &mut pixmap.as_mut(),
        );
        pixmap
            .encode_png()
            .map_err(|e| anyhow!("encoding a plot as PNG: {e}"))
    }
}

fn joint_panels(problem: &Problem, tr: &Trajectory) -> Vec<Panel> {
    let joints = problem.robot.joints();
    let panel = |title: &str, quantity: Quantity, values: &JointSeries| {
        let axis = units::axis_unit(&joints, quantity);
        let mixed = axis.contains(" or ");
        Panel {
            title: title.to_string(),
            x_label: "time (s)",
            y_label: axis,
            series: joints
                .iter()
                .enumerate()
                .map(|(i, j)| {
                    let label = if mixed {
                        units::labelled(j, quantity)
                    } else {
                        j.name.clone()
                    };
                    Series::new(label, tr.t.clone(), values.joint(i), Style::Line(i))
                })
                .collect(),
            log_y: false,
        }
    };
    let mut panels = vec![
        panel("joint positions q", Quantity::Position, &tr.q),
        panel("joint velocities q̇", Quantity::Velocity, &tr.qd),
        panel("joint accelerations q̈", Quantity::Acceleration, &tr.qdd),
    ];
    let jerk = problem.limits.jerk.as_deref();
    panels.extend(rate_panel(
        &jerk_title("joint jerks d³q/dt³", &problem.limits),
        &joints,
        &tr.t,
        &tr.qddd,
        jerk,
        Quantity::Jerk,
    ));
    panels
}

/// The jerk plot's title; without third-order limits `s̈` and so `q̈` may jump at grid points
/// (formulation §8), where the jerk is an impulse the curve cannot show: the title says so.
pub fn jerk_title(title: &str, limits: &ctopp::Limits) -> String {
    if limits.jerk.is_none() && limits.torque_rate.is_none() {
        format!("{title} within grid intervals (no jerk limit: q̈ may jump at grid points)")
    } else {
        title.to_string()
    }
}

/// A third-order quantity per joint (jerk, torque rate) against time, with its symmetric
/// limits `±Lᵢ` dotted in the joint's colour when set; none when a value is not finite.
fn rate_panel(
    title: &str,
    joints: &[ctopp::model::robot::JointInfo],
    t: &[f64],
    values: &JointSeries,
    limits: Option<&[f64]>,
    quantity: Quantity,
) -> Option<Panel> {
    let axis = units::axis_unit(joints, quantity);
    let mixed = axis.contains(" or ");
    let mut series = Vec::new();
    for (i, j) in joints.iter().enumerate() {
        let v = values.joint(i);
        if v.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let label = if mixed {
            units::labelled(j, quantity)
        } else {
            j.name.clone()
        };
        series.push(Series::new(label, t.to_vec(), v, Style::Line(i)));
    }
    let span = vec![0.0, t.last().copied().unwrap_or(0.0)];
    for (i, l) in limits.unwrap_or_default().iter().enumerate() {
        for (k, v) in [*l, -*l].into_iter().enumerate() {
            let first = i == 0 && k == 0;
            let label = if first {
                "limits ±Lᵢ (joint colours)"
            } else {
                ""
            };
            series.push(Series::new(
                label,
                span.clone(),
                vec![v, v],
                Style::Dotted(i),
            ));
        }
    }
    Some(Panel {
        title: title.to_string(),
        x_label: "time (s)",
        y_label: axis,
        series,
        log_y: false,
    })
}

fn torque_panels(problem: &Problem, tr: &Trajectory) -> Vec<Panel> {
    let joints = problem.robot.joints();
    let duration = tr.t.last().copied().unwrap_or(0.0);
    let l = &problem.limits;
    joints
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let limit = |v: f64, label: &str| {
                Series::new(label, vec![0.0, duration], vec![v, v], Style::Limit)
            };
            let unit = units::unit(j.kind, Quantity::Effort);
            let what = if unit == "N" { "force" } else { "torque" };
            Panel {
                title: format!("{what} of {}", j.name),
                x_label: "time (s)",
                y_label: unit.into(),
                series: vec![
                    Series::new(
                        j.name.clone(),
                        tr.t.clone(),
                        tr.tau.joint(i),
                        Style::Line(i),
                    ),
                    limit(l.torque_max[i], "limits"),
                    limit(l.torque_min[i], ""),
                ],
                log_y: false,
            }
        })
        .collect()
}

/// The phase plane: the sampled `ṡ(s)` wide and light under the grid points' thin dark line
/// (they coincide where the trajectory is right), the speed caps dashed and dotted, clipped
/// at 1.5 × the top speed and marked where they are.
fn phase_panel(solution: &Solution, tr: &Trajectory) -> Panel {
    let p = solution.profile();
    let top = p.speeds().iter().copied().fold(0.0, f64::max).max(1e-9) * 1.5;
    let mut series = vec![
        Series::new(
            "ṡ(s), sampled trajectory",
            tr.s.clone(),
            tr.sd.clone(),
            Style::Under(0),
        ),
        Series::new(
            "ṡ at the grid points",
            p.s().to_vec(),
            p.speeds(),
            Style::Line(1),
        ),
    ];
    let bound = solution.constraints().b_max();
    if bound.iter().any(|b| b.is_finite()) {
        series.push(Series {
            clip: Some(top),
            ..Series::new(
                cap_label(solution.constraints()),
                p.s().to_vec(),
                bound.iter().map(|b| b.sqrt()).collect(),
                Style::Limit,
            )
        });
    }
    series.push(Series {
        clip: Some(top),
        ..Series::new(
            format!(
                "speed cap of the {} limits",
                row_kinds(solution.constraints())
            ),
            solution.samples().s_mid.clone(),
            solution
                .constraints()
                .max_speed_curve()
                .iter()
                .map(|b| b.sqrt())
                .collect(),
            Style::Dotted(3),
        )
    });
    Panel {
        title: "phase plane".into(),
        x_label: "path parameter s",
        y_label: "ṡ (1/s)".into(),
        series,
        log_y: false,
    }
}

/// Tool position, the SCARA's yaw, and the tool speed (against its limit when one is set), for
/// robots with tool kinematics.
fn tool_panels(problem: &Problem, tr: &Trajectory) -> Option<Vec<Panel>> {
    let tool = ctopp::outcome::tool_motion::tool_samples(problem, tr)?;
    let line = |label: &str, y: Vec<f64>, i: usize| Series {
        label: label.to_string(),
        x: tr.t.clone(),
        y,
        style: Style::Line(i),
        clip: None,
    };
    let axis = |i: usize| tool.iter().map(|r| r.position[i]).collect::<Vec<_>>();
    let mut panels = vec![Panel {
        title: "tool position".into(),
        x_label: "time (s)",
        y_label: "m".into(),
        series: vec![
            line("x", axis(0), 0),
            line("y", axis(1), 1),
            line("z", axis(2), 2),
        ],
        log_y: false,
    }];
    if let Some(poses) = tool_pose_series(problem, tr) {
        panels.push(Panel {
            title: "tool yaw".into(),
            x_label: "time (s)",
            y_label: "rad".into(),
            series: vec![line("yaw", poses.iter().map(|p| p[3]).collect(), 3)],
            log_y: false,
        });
    }
    let duration = tr.t.last().copied().unwrap_or(0.0);
    let with_limit = |mut series: Vec<Series>, limit: Option<f64>| {
        if let Some(v) = limit {
            series.push(Series {
                label: "limit".into(),
                x: vec![0.0, duration],
                y: vec![v, v],
                style: Style::Limit,
                clip: None,
            });
        }
        series
    };
    let limits = &problem.limits.tool;
    panels.push(Panel {
        title: "tool speed".into(),
        x_label: "time (s)",
        y_label: "m/s".into(),
        series: with_limit(
            vec![line("‖ṗ‖", tool.iter().map(|r| r.speed).collect(), 0)],
            limits.speed,
        ),
        log_y: false,
    });
    if limits.angular_speed.is_some() {
        panels.push(Panel {
            title: "tool angular speed".into(),
            x_label: "time (s)",
            y_label: "rad/s".into(),
            series: with_limit(
                vec![line(
                    "‖ω‖",
                    tool.iter().map(|r| r.angular_speed).collect(),
                    1,
                )],
                limits.angular_speed,
            ),
            log_y: false,
        });
    }
    if limits.acceleration.is_some() {
        panels.push(Panel {
            title: "tool acceleration".into(),
            x_label: "time (s)",
            y_label: "m/s²".into(),
            series: with_limit(
                vec![line(
                    "‖p̈‖",
                    tool.iter().map(|r| r.acceleration).collect(),
                    2,
                )],
                limits.acceleration,
            ),
            log_y: false,
        });
    }
    Some(panels)
}

fn tracking_panels(sims: &[SimulationReport]) -> Vec<Panel> {
    let label = |s: &SimulationReport| match s.controller {
        Controller::OpenLoop => "open loop".to_string(),
        Controller::ComputedTorque { kp, kd } => format!("computed torque (kp {kp}, kd {kd})"),
    };
    // errors can be exactly zero at t = 0: floor them for the log axis
    let floor = |v: &[f64]| v.iter().map(|e| e.max(1e-16)).collect::<Vec<_>>();
    let mut panels = vec![Panel {
        title: "simulated tracking error ‖q − q_d‖".into(),
        x_label: "time (s)",
        y_label: "rad, m".into(),
        series: sims
            .iter()
            .enumerate()
            .map(|(i, s)| Series {
                label: label(s),
                x: s.t.clone(),
                y: floor(&s.joint_error),
                style: Style::Line(i),
                clip: None,
            })
            .collect(),
        log_y: true,
    }];
    if sims.iter().all(|s| s.tool_error.is_some()) {
        panels.push(Panel {
            title: "simulated tool position error".into(),
            x_label: "time (s)",
            y_label: "m".into(),
            series: sims
                .iter()
                .enumerate()
                .filter_map(|(i, s)| {
                    Some(Series {
                        label: label(s),
                        x: s.t.clone(),
                        y: floor(s.tool_error.as_ref()?),
                        style: Style::Line(i),
                        clip: None,
                    })
                })
                .collect(),
            log_y: true,
        });
    }
    panels
}

/// Tool pose `(x, y, z, yaw)` at every sample, for robots with tool kinematics.
fn tool_pose_series(problem: &Problem, tr: &Trajectory) -> Option<Vec<[f64; 4]>> {
    let kin = problem.robot.tool_kinematics()?;
    if tr.dof != 4 {
        return None;
    }
    Some(
        (0..tr.len())
            .map(|j| {
                let q = ctopp::model::robot::ToolPose::from_column_slice(tr.q.at(j));
                kin.forward_kinematics(&q).into()
            })
            .collect(),
    )
}

fn range(panel: &Panel, pick: impl Fn(&Series) -> Vec<f64>) -> (f64, f64) {
    let (lo, hi) = panel
        .series
        .iter()
        .flat_map(|s| pick(s).into_iter())
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-3 * (1.0 + lo.abs().max(hi.abs())));
    (lo - pad, hi + pad)
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, panels: &[Panel]) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing a plot: {e}");
    root.fill(&WHITE).map_err(err)?;
    for (area, panel) in root.split_evenly((panels.len(), 1)).iter().zip(panels) {
        draw_panel(area, panel).map_err(err)?;
    }
    root.present().map_err(err)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let width = area.dim_in_pixel().0;
    let (data_area, legend_area) = area.split_horizontally(width.saturating_sub(LEGEND_WIDTH));
    let (x0, x1) = range(panel, |s| s.x.clone());
    let (y0, y1) = range(panel, Series::shown);
    let mut builder = ChartBuilder::on(&data_area);
    builder
        .caption(&panel.title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(60);
    let x_digits = units::tick_digits((x1 - x0) / 10.0);
    let x_ticks = move |v: &f64| units::tick(*v, x_digits);
    if panel.log_y {
        let (lo, hi) = positive_range(panel);
        let mut chart = builder.build_cartesian_2d(x0..x1, (lo..hi).log_scale())?;
        chart
            .configure_mesh()
            .x_desc(panel.x_label)
            .y_desc(panel.y_label.as_str())
            .x_label_formatter(&x_ticks)
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()?;
        draw_series(&mut chart, panel)?;
    } else {
        let mut chart = builder.build_cartesian_2d(x0..x1, y0..y1)?;
        let y_digits = units::tick_digits((y1 - y0) / 10.0);
        chart
            .configure_mesh()
            .x_desc(panel.x_label)
            .y_desc(panel.y_label.as_str())
            .x_label_formatter(&x_ticks)
            .y_label_formatter(&|v| units::tick(*v, y_digits))
            .draw()?;
        draw_series(&mut chart, panel)?;
    }
    draw_legend(&legend_area, panel)
}

/// The legend in its own column right of the data: a sample of each line and its label, and a
/// line per clipped curve saying where it is cut.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let font = ("sans-serif", 13).into_font().color(&BLACK);
    let mut y = 40;
    for s in panel.series.iter().filter(|s| !s.label.is_empty()) {
        let sample = [(4, y), (30, y)];
        let (color, width) = stroke(s.style);
        match s.style {
            Style::Limit => {
                for x in [4, 19] {
                    area.draw(&PathElement::new(
                        [(x, y), (x + 11, y)],
                        color.stroke_width(width),
                    ))?;
                }
            }
            Style::Dotted(_) => {
                for x in (4..=30).step_by(6) {
                    area.draw(&Circle::new((x, y), 1, color.filled()))?;
                }
            }
            _ => area.draw(&PathElement::new(sample, color.stroke_width(width)))?,
        }
        area.draw(&Text::new(s.label.clone(), (36, y - 7), font.clone()))?;
        y += 18;
        if s.is_clipped() {
            let top = s.clip.unwrap_or(f64::INFINITY);
            area.draw(&TriangleMarker::new((17, y), 4, color.filled()))?;
            area.draw(&Text::new(
                format!("above {}: clipped", units::tick(top, 3)),
                (36, y - 7),
                font.clone(),
            ))?;
            y += 18;
        }
    }
    Ok(())
}

/// A style's colour and line width.
fn stroke(style: Style) -> (RGBAColor, u32) {
    match style {
        Style::Line(i) => (palette(i).to_rgba(), 2),
        Style::Under(i) => (palette(i).mix(0.45), 6),
        Style::Dotted(i) => (palette(i).to_rgba(), 2),
        Style::Limit => (rgb(LIMIT_RGB).to_rgba(), 2),
    }
}

fn positive_range(panel: &Panel) -> (f64, f64) {
    let values = panel
        .series
        .iter()
        .flat_map(|s| s.y.iter().copied())
        .filter(|v| *v > 0.0);
    let (lo, hi) = values.fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo.is_finite() {
        (lo / 2.0, (hi * 2.0).max(lo))
    } else {
        (1e-16, 1.0)
    }
}

fn draw_series<'a, DB: DrawingBackend + 'a, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    panel: &Panel,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    // wide "under" curves first, then the limits, so that a curve on the same values (riding
    // a limit, or the grid points on the samples) is drawn over them and stays visible
    let layer = |s: &&Series| match s.style {
        Style::Under(_) => 0,
        Style::Limit => 1,
        _ => 2,
    };
    let mut order: Vec<&Series> = panel.series.iter().collect();
    order.sort_by_key(layer);
    for s in order {
        let shown = s.shown();
        let points: Vec<(f64, f64)> = s.x.iter().copied().zip(shown.iter().copied()).collect();
        let (color, width) = stroke(s.style);
        let line = color.stroke_width(width);
        match s.style {
            Style::Limit => {
                chart.draw_series(DashedLineSeries::new(points.iter().copied(), 8, 5, line))?;
            }
            Style::Dotted(_) => {
                chart.draw_series(DashedLineSeries::new(points.iter().copied(), 3, 4, line))?;
            }
            _ => {
                chart.draw_series(LineSeries::new(points.iter().copied(), line))?;
            }
        }
        if let Some(top) = s.clip {
            let stride = (points.len() / 60).max(1);
            let marks = points
                .iter()
                .zip(&s.y)
                .filter(|(_, v)| **v > top)
                .step_by(stride)
                .map(|(p, _)| TriangleMarker::new(*p, 4, color.filled()));
            chart.draw_series(marks)?;
        }
    }
    Ok(())
}

/// The legend of the caps `b̄_k`, naming the kinds that set them ("cap of the velocity limits").
pub fn cap_label(constraints: &ctopp::Constraints) -> String {
    let kinds = (0..constraints.b_max().len()).filter_map(|k| constraints.b_max_source(k));
    format!("cap of the {} limits", kind_names(kinds.map(|c| c.kind)))
}

/// The kinds whose linear rows make the maximum-velocity curve ("torque and acceleration").
pub fn row_kinds(constraints: &ctopp::Constraints) -> String {
    kind_names(constraints.rows().iter().map(|r| r.kind))
}

/// Each kind once, in order of appearance, joined by "and" ("row" when there is none).
fn kind_names(kinds: impl Iterator<Item = ctopp::LimitKind>) -> String {
    let mut seen: Vec<ctopp::LimitKind> = Vec::new();
    for kind in kinds {
        if !seen.contains(&kind) {
            seen.push(kind);
        }
    }
    let names: Vec<&str> = seen.iter().map(|k| k.name()).collect();
    if names.is_empty() {
        return "row".into();
    }
    names.join(" and ")
}

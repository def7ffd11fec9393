//! The report's 3-D view of the robot moving along its path: the chain drawn through its
//! joint-frame origins ([`ctopp::Robot::frame_origins`]), the URDF's meshes on their link
//! frames ([`ctopp::Robot::link_poses`], see [`crate::meshes`]), the tool path as a curve, and
//! one plotly animation frame per shown instant with play / pause buttons and a time slider.

use ctopp::{Problem, Trajectory};
use plotly::common::{Anchor, Font, Line, Marker, Mode, Title};
use plotly::layout::update_menu::{ButtonBuilder, UpdateMenu, UpdateMenuType};
use plotly::layout::{
    Animation, AnimationMode, AnimationOptions, AspectMode, Axis, Frame, FrameSettings,
    LayoutScene, Legend, Margin, Slider, SliderCurrentValue, SliderStepBuilder, TransitionSettings,
};
use plotly::{Layout, Mesh3D, Plot, Scatter3D, Traces};

use crate::meshes::{robot_meshes, LinkMesh};
use crate::report_figures::{colour, short, Figure, LIMIT_COLOUR};

/// Most animation frames the view carries (the page stays small whatever the trajectory).
pub const MAX_FRAMES: usize = 300;
/// Most animation frames with meshes: each carries every mesh vertex, so the meshes add at most
/// 60 × [`crate::meshes::MAX_MESH_VERTICES`] × 3 coordinates (≤ 7 bytes each: 3.2 MB; with
/// plotly.js's 4.7 MB and the other figures a page stays under 10 MB).
pub const MAX_MESH_FRAMES: usize = 60;
/// The meshes' colour where the URDF gives none.
pub const MESH_COLOUR: &str = "#2f6db5";
/// Most points of the drawn tool path.
const MAX_PATH_POINTS: usize = 2000;
/// The element id of the 3-D view (the page's self-check looks for it).
pub const ROBOT_VIEW_ID: &str = "robot-view";

/// Trajectory sample indices, at most `max`, evenly spread, first and last included.
pub fn frame_indices(samples: usize, max: usize) -> Vec<usize> {
    if samples == 0 || max == 0 {
        return Vec::new();
    }
    if samples <= max {
        return (0..samples).collect();
    }
    let last = samples - 1;
    let mut keep: Vec<usize> = (0..max)
        .map(|k| (k as f64 * last as f64 / (max - 1).max(1) as f64).round() as usize)
        .collect();
    keep.dedup();
    keep
}

/// The chain's origins at sample `j`, as three coordinate lists.
fn chain_at(problem: &Problem, tr: &Trajectory, j: usize) -> Option<[Vec<f64>; 3]> {
    let origins = problem.robot.frame_origins(tr.q.at(j))?;
    Some(std::array::from_fn(|axis| {
        origins.iter().map(|o| short(o[axis])).collect()
    }))
}

fn chain_trace(xyz: [Vec<f64>; 3]) -> Box<Scatter3D<f64, f64, f64>> {
    let [x, y, z] = xyz;
    Scatter3D::new(x, y, z)
        .name("robot (joint frames)")
        .mode(Mode::LinesMarkers)
        .line(Line::new().color("#333333").width(8.0))
        .marker(Marker::new().size(5).color(colour(0)))
}

fn tool_marker(p: [f64; 3]) -> Box<Scatter3D<f64, f64, f64>> {
    Scatter3D::new(vec![short(p[0])], vec![short(p[1])], vec![short(p[2])])
        .name("tool")
        .mode(Mode::Markers)
        .marker(Marker::new().size(7).color(LIMIT_COLOUR))
}

/// Equal-length axis ranges around every drawn point (a cube: lengths look true).
fn cube_ranges(points: impl Iterator<Item = [f64; 3]>) -> [(f64, f64); 3] {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for i in 0..3 {
            if p[i].is_finite() {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
            }
        }
    }
    let half = (0..3)
        .map(|i| (hi[i] - lo[i]) / 2.0)
        .filter(|h| h.is_finite())
        .fold(0.05, f64::max)
        * 1.1;
    std::array::from_fn(|i| {
        let c = if lo[i].is_finite() {
            (lo[i] + hi[i]) / 2.0
        } else {
            0.0
        };
        (c - half, c + half)
    })
}

/// A mesh coordinate rounded to 1 mm (the page carries it once per frame; decimated meshes
/// are coarser than that).
fn to_mm(v: f64) -> f64 {
    (v * 1e3).round() / 1e3
}

/// Each mesh's vertices at sample `j`, placed by the link poses.
fn meshes_at(
    problem: &Problem,
    tr: &Trajectory,
    meshes: &[LinkMesh],
    j: usize,
) -> Option<Vec<[Vec<f64>; 3]>> {
    if meshes.is_empty() {
        return Some(Vec::new());
    }
    let poses = problem.robot.link_poses(tr.q.at(j))?;
    meshes
        .iter()
        .map(|m| {
            let v = m.mesh.transformed(poses.get(m.link)?);
            Some(std::array::from_fn(|axis| {
                v.iter().map(|p| to_mm(p[axis])).collect()
            }))
        })
        .collect()
}

/// A link mesh's trace with its triangles and look, for the first drawing. The meshes share
/// one legend entry (the first's, `first`): a click hides them all.
fn mesh_trace(m: &LinkMesh, xyz: [Vec<f64>; 3], first: bool) -> Box<Mesh3D<f64, f64, f64>> {
    let [x, y, z] = xyz;
    let index = |c: usize| m.mesh.triangles.iter().map(|t| t[c] as usize).collect();
    let name = if first {
        "URDF meshes".to_string()
    } else {
        format!("mesh {}", m.name)
    };
    Mesh3D::new(x, y, z, Some(index(0)), Some(index(1)), Some(index(2)))
        .name(name)
        .legend_group("meshes")
        .show_legend(first)
        .color(m.colour.clone().unwrap_or_else(|| MESH_COLOUR.to_string()))
        .opacity(0.7)
        .flat_shading(true)
}

/// A mesh's coordinates alone, for an animation frame (plotly keeps the rest of the trace).
fn mesh_moved(xyz: [Vec<f64>; 3]) -> Box<Mesh3D<f64, f64, f64>> {
    let [x, y, z] = xyz;
    Mesh3D::new(x, y, z, None, None, None)
}

/// The 3-D view, or `None` for a robot whose model gives no joint frames.
pub fn robot_figure(problem: &Problem, tr: &Trajectory) -> Option<Figure> {
    let found = robot_meshes(problem.robot.as_ref());
    let meshes = &found.links;
    let max_frames = if meshes.is_empty() {
        MAX_FRAMES
    } else {
        MAX_MESH_FRAMES
    };
    let shown = frame_indices(tr.len(), max_frames);
    let placed: Vec<Vec<[Vec<f64>; 3]>> = shown
        .iter()
        .map(|&j| meshes_at(problem, tr, meshes, j))
        .collect::<Option<_>>()?;
    let chains: Vec<[Vec<f64>; 3]> = shown
        .iter()
        .map(|&j| chain_at(problem, tr, j))
        .collect::<Option<_>>()?;
    let tool = |c: &[Vec<f64>; 3]| -> [f64; 3] {
        std::array::from_fn(|i| c[i].last().copied().unwrap_or(0.0))
    };
    let path: Vec<[f64; 3]> = frame_indices(tr.len(), MAX_PATH_POINTS)
        .iter()
        .filter_map(|&j| problem.robot.frame_origins(tr.q.at(j))?.last().copied())
        .collect();
    let first = chains.first()?.clone();
    let mut plot = Plot::new();
    let coords = |i: usize| path.iter().map(|p| short(p[i])).collect::<Vec<_>>();
    plot.add_trace(
        Scatter3D::new(coords(0), coords(1), coords(2))
            .name("tool path")
            .mode(Mode::Lines)
            .line(Line::new().color(colour(1)).width(4.0)),
    );
    plot.add_trace(chain_trace(first.clone()));
    plot.add_trace(tool_marker(tool(&first)));
    for (k, (m, xyz)) in meshes.iter().zip(placed.first()?).enumerate() {
        plot.add_trace(mesh_trace(m, xyz.clone(), k == 0));
    }
    let names: Vec<String> = shown.iter().map(|j| format!("{j}")).collect();
    let traces: Vec<usize> = (1..3 + meshes.len()).collect();
    for ((chain, at), name) in chains.iter().zip(&placed).zip(&names) {
        let mut data = Traces::new();
        data.push(chain_trace(chain.clone()));
        data.push(tool_marker(tool(chain)));
        for xyz in at {
            data.push(mesh_moved(xyz.clone()));
        }
        plot.add_frame(
            Frame::new()
                .name(name.as_str())
                .traces(traces.clone())
                .data(data),
        );
    }
    let all = chains
        .iter()
        .flat_map(points)
        .chain(placed.iter().flatten().flat_map(points))
        .chain(path.iter().copied());
    plot.set_layout(layout(cube_ranges(all), tr, &shown, &names));
    Some(Figure {
        id: ROBOT_VIEW_ID.to_string(),
        title: "The robot along its path".to_string(),
        note: found.note,
        plot,
    })
}

/// The points of three coordinate lists.
fn points(c: &[Vec<f64>; 3]) -> impl Iterator<Item = [f64; 3]> + '_ {
    (0..c[0].len()).map(move |k| [c[0][k], c[1][k], c[2][k]])
}

/// Immediate, non-interpolated frame changes (3-D traces redraw; they do not tween).
fn step_options(frame_ms: usize) -> AnimationOptions {
    AnimationOptions::new()
        .mode(AnimationMode::Immediate)
        .frame(FrameSettings::new().duration(frame_ms).redraw(true))
        .transition(TransitionSettings::new().duration(0))
}

fn layout(ranges: [(f64, f64); 3], tr: &Trajectory, shown: &[usize], names: &[String]) -> Layout {
    let axis = |title: &str, (lo, hi): (f64, f64)| {
        Axis::new()
            .title(Title::with_text(title))
            .range(vec![short(lo), short(hi)])
            .auto_range(false)
    };
    let duration = tr.t.last().copied().unwrap_or(0.0);
    // play in real time: one frame per shown interval, at least 20 ms apart
    let frame_ms = ((duration * 1e3) / shown.len().max(1) as f64)
        .round()
        .max(20.0) as usize;
    let steps = shown
        .iter()
        .zip(names)
        .filter_map(|(&j, name)| {
            SliderStepBuilder::new()
                .label(format!("{:.3}", tr.t[j]))
                .value(name.as_str())
                .animation(Animation::frames(vec![name.clone()]).options(step_options(0)))
                .build()
                .ok()
        })
        .collect();
    let buttons = [
        ButtonBuilder::new()
            .label("▶ play")
            .animation(Animation::all_frames().options(step_options(frame_ms).fromcurrent(true))),
        ButtonBuilder::new()
            .label("❚❚ pause")
            .animation(Animation::pause()),
    ]
    .into_iter()
    .filter_map(|b| b.build().ok())
    .collect();
    Layout::new()
        .height(620)
        .legend(Legend::new().x(0.0).y(1.0))
        .margin(Margin::new().left(0).right(0).top(10).bottom(10))
        .scene(
            LayoutScene::new()
                .aspect_mode(AspectMode::Cube)
                .x_axis(axis("x (m)", ranges[0]))
                .y_axis(axis("y (m)", ranges[1]))
                .z_axis(axis("z (m)", ranges[2])),
        )
        .update_menus(vec![UpdateMenu::new()
            .ty(UpdateMenuType::Buttons)
            .buttons(buttons)
            .x(0.0)
            .y(0.0)
            .x_anchor(Anchor::Left)
            .y_anchor(Anchor::Top)])
        .sliders(vec![Slider::new()
            .active(0)
            // 300 step labels would overprint: hide them, the current value says the time
            .font(Font::new().color("rgba(0,0,0,0)"))
            .tick_length(0)
            .minor_tick_length(0)
            .steps(steps)
            .x(0.15)
            .length(0.85)
            .y(0.0)
            .y_anchor(Anchor::Top)
            .current_value(
                SliderCurrentValue::new()
                    .prefix("t = ")
                    .suffix(" s")
                    .font(Font::new().color("#222222").size(14))
                    .visible(true),
            )])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_bounded_and_span_the_trajectory() {
        assert_eq!(frame_indices(5, 300), vec![0, 1, 2, 3, 4]);
        let k = frame_indices(100_000, MAX_FRAMES);
        assert_eq!(k.len(), MAX_FRAMES);
        assert_eq!((k[0], *k.last().unwrap()), (0, 99_999));
        assert!(k.windows(2).all(|w| w[0] < w[1]));
        assert!(frame_indices(0, 300).is_empty());
        assert_eq!(frame_indices(7, 1), vec![0]);
    }
}

//! `report.html` in a real headless browser (Debian's `chromium`): the page loads from a file
//! with no script error, every figure renders, the 3-D view draws the robot and its tool path,
//! moving the time slider moves the robot, and a screenshot is not blank.
//!
//! Without chromium the test says so and passes locally; under CI (`CI` set) it fails, since
//! `.ci/run` installs chromium.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::mesh_arm::{tetra_faces, write_arm};
use common::{ctopp, examples, stderr};

/// Longest a browser run may take before it is killed.
const BROWSER_TIMEOUT: Duration = Duration::from_secs(120);
/// Largest report accepted: plotly.js (4.7 MB) and bounded data.
const MAX_REPORT_BYTES: u64 = 12 << 20;

fn chromium() -> Option<PathBuf> {
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .find_map(|name| {
            let ok = Command::new(name)
                .arg("--version")
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status()
                .is_ok_and(|s| s.success());
            ok.then(|| PathBuf::from(name))
        })
}

/// The browser, or `None` (with a message) where it is absent outside CI.
fn browser_or_skip() -> Option<PathBuf> {
    match chromium() {
        Some(b) => Some(b),
        None if std::env::var_os("CI").is_some() => {
            panic!("chromium is not installed: .ci/run installs it (apt-get install chromium)")
        }
        None => {
            eprintln!("SKIPPED: chromium is not installed (apt-get install chromium); the report was not opened in a browser");
            None
        }
    }
}

/// One browser at a time: two at once on a 2-core machine starve each other's timers.
static BROWSER: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Runs headless chromium on `url` with `extra` flags; its standard output (into a file: the
/// dumped page holds plotly.js, far more than a pipe buffers while we wait).
fn run_browser(browser: &Path, url: &str, extra: &[&str]) -> String {
    let _one = BROWSER
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let profile = tempfile::tempdir().unwrap();
    let dump = profile.path().join("stdout.html");
    let mut child = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--enable-unsafe-swiftshader",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--virtual-time-budget=60000",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(extra)
        .arg(url)
        .stdout(std::fs::File::create(&dump).unwrap())
        .stderr(Stdio::null())
        .spawn()
        .expect("chromium starts");
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > BROWSER_TIMEOUT {
            let _ = child.kill();
            panic!("chromium took more than {BROWSER_TIMEOUT:?} on {url}");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    String::from_utf8_lossy(&std::fs::read(&dump).unwrap()).into_owned()
}

/// The value of `data-NAME` on the dumped page's `<body>`.
fn body_attribute(dom: &str, name: &str) -> Option<String> {
    let start = dom.find("<body")?;
    let tag = &dom[start..start + dom[start..].find('>')?];
    let key = format!("data-{name}=\"");
    let from = tag.find(&key)? + key.len();
    Some(tag[from..from + tag[from..].find('"')?].to_string())
}

/// Solves `args` into a fresh folder; the report's path.
fn report_of(args: &[&str], dir: &Path) -> PathBuf {
    let mut all = args.to_vec();
    all.extend(["--out", "out", "--no-plots"]);
    let o = ctopp(&all, dir);
    assert!(o.status.success(), "{}", stderr(&o));
    dir.join("out/report.html")
}

/// Opens the report, checks what it recorded; returns the figure count and the page's DOM.
fn check_in_browser(browser: &Path, report: &Path) -> (usize, String) {
    check_in_browser_with(browser, report, 200)
}

/// [`check_in_browser`], with at least `min_pixels` of both the tool path and the links.
fn check_in_browser_with(browser: &Path, report: &Path, min_pixels: usize) -> (usize, String) {
    let url = format!("file://{}", report.canonicalize().unwrap().display());
    let dom = run_browser(browser, &format!("{url}#selftest"), &["--dump-dom"]);
    let attr = |name| body_attribute(&dom, name);
    assert_eq!(attr("errors"), None, "the page reported script errors");
    assert_eq!(
        attr("selftest").as_deref(),
        Some("done"),
        "the self-check finished"
    );
    let figures: usize = attr("figures")
        .expect("the figures were drawn")
        .parse()
        .unwrap();
    assert_eq!(
        attr("rendered"),
        Some(figures.to_string()),
        "every figure rendered"
    );
    assert_eq!(
        attr("slider").as_deref(),
        Some("moved"),
        "the slider moves the robot"
    );
    // the slider stopped where it was pressed, not at the start
    assert!(
        !dom.contains("t = 0.000 s"),
        "the time readout still says t = 0"
    );
    let pixels = attr("robot-pixels").expect("the 3-D view was counted");
    let counts: Vec<usize> = pixels
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    assert!(
        counts.len() == 2 && counts.iter().all(|&n| n > min_pixels),
        "the 3-D view draws the tool path and the links: {pixels}"
    );
    (figures, dom)
}

/// Share of the screenshot's pixels that are not white, and its distinct colours.
fn screenshot_content(browser: &Path, report: &Path, dir: &Path) -> (f64, usize) {
    let url = format!("file://{}", report.canonicalize().unwrap().display());
    let shot = dir.join("shot.png");
    run_browser(
        browser,
        &url,
        &[
            "--window-size=1200,1600",
            &format!("--screenshot={}", shot.display()),
        ],
    );
    let png = std::fs::read(&shot).expect("chromium wrote the screenshot");
    let pixmap = resvg::tiny_skia::Pixmap::decode_png(&png).unwrap();
    let px = pixmap.pixels();
    let inked = px
        .iter()
        .filter(|p| p.red() < 240 || p.green() < 240 || p.blue() < 240)
        .count();
    let mut colours: Vec<u32> = px
        .iter()
        .map(|p| u32::from_be_bytes([0, p.red(), p.green(), p.blue()]))
        .collect();
    colours.sort_unstable();
    colours.dedup();
    (inked as f64 / px.len() as f64, colours.len())
}

fn assert_self_contained(report: &Path) {
    let size = std::fs::metadata(report).unwrap().len();
    assert!(size < MAX_REPORT_BYTES, "report.html is {size} bytes");
    let html = std::fs::read_to_string(report).unwrap();
    for external in ["<script src", "<link ", "@import", "<img src=\"http"] {
        assert!(!html.contains(external), "report.html loads `{external}`");
    }
    assert!(html.contains("Plotly.newPlot"));
}

#[test]
fn the_demo_report_renders_and_animates_in_a_browser() {
    let dir = tempfile::tempdir().unwrap();
    let report = report_of(&["demo"], dir.path());
    assert_self_contained(&report);
    let Some(browser) = browser_or_skip() else {
        return;
    };
    // the 3-D view, 4 joint figures (q to jerk), 4 torques, the phase plane, 2 tool figures
    assert_eq!(check_in_browser(&browser, &report).0, 12);
    let (inked, colours) = screenshot_content(&browser, &report, dir.path());
    assert!(
        inked > 0.03,
        "the screenshot is nearly blank ({inked:.3} inked)"
    );
    assert!(colours > 50, "the screenshot has {colours} colours");
}

#[test]
fn a_urdf_arm_report_renders_in_a_browser() {
    let dir = tempfile::tempdir().unwrap();
    let problem = examples().join("ur5_circle.toml");
    let report = report_of(&["solve", problem.to_str().unwrap()], dir.path());
    assert_self_contained(&report);
    let Some(browser) = browser_or_skip() else {
        return;
    };
    // the 3-D view, 4 joint figures (q to jerk), 6 torques, the phase plane, 2 tool figures
    assert_eq!(check_in_browser(&browser, &report).0, 14);
}

/// The `<td>` of the summary row `key`.
fn summary_row(html: &str, key: &str) -> String {
    let from = html
        .find(&format!("<tr><th>{key}</th><td>"))
        .unwrap_or_else(|| panic!("no summary row `{key}`"));
    let rest = &html[from..];
    let start = rest.find("<td>").unwrap() + 4;
    rest[start..rest.find("</td>").unwrap()].to_string()
}

#[test]
fn the_franka_report_shows_jerk_torque_rates_and_the_third_order_summary() {
    let dir = tempfile::tempdir().unwrap();
    let problem = examples().join("panda_franka.toml");
    let report = report_of(&["solve", problem.to_str().unwrap(), "--plain"], dir.path());
    let html = std::fs::read_to_string(&report).unwrap();
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("out/summary.json")).unwrap(),
    )
    .unwrap();
    for id in ["\"joints-qddd\"", "\"torque-rates\""] {
        assert!(html.contains(id), "no figure {id}");
    }
    // a dashed ±limit pair per joint in each of the two figures
    assert_eq!(
        html.matches("\"name\":\"±limit of panda_joint").count(),
        2 * 2 * 7
    );
    // joint 2's jerk limit (3750 rad/s³) and the torque-rate limit (1000 N·m/s), both signs
    for v in ["3750.0", "-3750.0", "1000.0", "-1000.0"] {
        assert!(
            html.contains(&format!("\"y\":[{v},{v}]")),
            "no limit line at {v}"
        );
    }
    let third = &summary["third_order"];
    let iterates = third["iterations"].as_u64().unwrap();
    assert!(summary_row(&html, "third order").starts_with(&format!("{iterates} SCP iterates")));
    // the cost over the second-order optimum, recomputed from summary.json
    let (t, t2) = (
        summary["duration"].as_f64().unwrap(),
        third["second_order_duration"].as_f64().unwrap(),
    );
    let cost = summary_row(&html, "cost of jerk limits");
    assert!(
        cost.contains(&format!("(+{:.2} %)", (t / t2 - 1.0) * 100.0)),
        "{cost}"
    );
    let largest = |key: &str| {
        third
            .pointer(key)
            .and_then(|v| v.as_array())
            .unwrap()
            .iter()
            .filter_map(|x| x.as_f64())
            .fold(0.0, f64::max)
    };
    let used = summary_row(&html, "largest third-order use");
    assert!(
        used.contains(&format!("jerk {:.4}", largest("/jerk_ratio"))),
        "{used}"
    );
    let rate = format!("torque rate {:.4}", largest("/torque_rate_ratio"));
    assert!(used.contains(&rate), "{used}");
    let differences = summary_row(&html, "finite differences");
    let jerk = format!("{:.4} of the jerk", largest("/differences/jerk"));
    assert!(differences.contains(&jerk), "{differences}");
    let Some(browser) = browser_or_skip() else {
        return;
    };
    // the 3-D view, 4 joint figures, 7 torques, the torque rates, the phase plane, 2 tool figures
    assert_eq!(check_in_browser(&browser, &report).0, 16);
}

#[test]
fn a_report_without_third_order_limits_has_no_third_order_rows() {
    let dir = tempfile::tempdir().unwrap();
    let html = std::fs::read_to_string(report_of(&["demo"], dir.path())).unwrap();
    assert!(
        html.contains("\"joints-qddd\""),
        "the jerk figure is always drawn"
    );
    assert!(!html.contains("\"torque-rates\""));
    assert!(!html.contains("±limit of"));
    assert!(!html.contains("<tr><th>third order</th>"));
}

#[test]
fn no_report_skips_the_page() {
    let dir = tempfile::tempdir().unwrap();
    let o = ctopp(
        &["demo", "--out", "out", "--no-plots", "--no-report"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!dir.path().join("out/report.html").exists());
    assert!(dir.path().join("out/summary.json").exists());
}

#[test]
fn the_report_stays_small_for_a_long_trajectory() {
    let dir = tempfile::tempdir().unwrap();
    let text = ctopp_cli::problem_file::EXAMPLE.replace("rate_hz = 1000.0", "rate_hz = 100000.0");
    assert!(text.contains("rate_hz = 100000.0"));
    std::fs::write(dir.path().join("p.toml"), text).unwrap();
    let report = report_of(&["solve", "p.toml"], dir.path());
    let html = std::fs::read_to_string(&report).unwrap();
    // 110 000 samples: the page carries at most 300 animation frames and thinned curves
    let frames = html.matches("\"traces\":[1,2]").count();
    assert!((2..=300).contains(&frames), "{frames} frames");
    assert!(html.len() < 7 << 20, "report.html is {} bytes", html.len());
}

/// Pixels of the meshes' default blue the self-check counted (`data-mesh-pixels`).
fn mesh_pixels(dom: &str) -> usize {
    body_attribute(dom, "mesh-pixels")
        .and_then(|n| n.parse().ok())
        .expect("the mesh pixels were counted")
}

#[test]
fn a_urdf_with_mesh_files_draws_them_and_the_slider_moves_them() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = write_arm(dir.path(), &tetra_faces());
    let o = ctopp(&["example", "--urdf", urdf.to_str().unwrap()], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(dir.path().join("problem.toml"), &o.stdout).unwrap();
    let report = report_of(&["solve", "problem.toml"], dir.path());
    assert_self_contained(&report);
    let Some(browser) = browser_or_skip() else {
        return;
    };
    // a small arm: its tool path is short, partly behind the tool marker
    let (_, dom) = check_in_browser_with(&browser, &report, 80);
    assert_eq!(body_attribute(&dom, "meshes").as_deref(), Some("4"));
    assert_eq!(
        body_attribute(&dom, "mesh-slider").as_deref(),
        Some("moved"),
        "the slider moves the meshes"
    );
    // the same view without meshes (the demo's) has only the chain's few blue markers
    let demo_dir = tempfile::tempdir().unwrap();
    let demo = report_of(&["demo"], demo_dir.path());
    let (_, demo_dom) = check_in_browser(&browser, &demo);
    let (with, without) = (mesh_pixels(&dom), mesh_pixels(&demo_dom));
    assert!(
        with > 2000 && with > 5 * without,
        "mesh pixels: {with} with meshes, {without} without"
    );
}

//! The figure flags shared by `check --plot`, `sweep --plot` and `report`, on the paper's
//! example: what they change in the files written, and how bad values are reported.

mod common;

use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_ddgame");

fn paper() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../testdata/paper/problem.json")
        .to_string_lossy()
        .into_owned()
}

/// A fresh, empty scratch folder.
fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("run ddgame")
}

fn ok(args: &[&str]) {
    let out = run(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn png_size(path: &Path) -> (u32, u32) {
    let png = std::fs::read(path).expect("png written");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
    (
        u32::from_be_bytes(png[16..20].try_into().unwrap()),
        u32::from_be_bytes(png[20..24].try_into().unwrap()),
    )
}

fn svg(path: &Path) -> String {
    std::fs::read_to_string(path).expect("svg written")
}

#[test]
fn report_draws_with_the_figure_flags() {
    let dir = common::scratch("figures", "report");
    let out = dir.to_string_lossy().into_owned();
    ok(&[
        "report",
        &paper(),
        "--t-max",
        "20",
        "--out-dir",
        &out,
        "--figure-width",
        "480",
        "--figure-height",
        "360",
        "--dpi",
        "96",
        "--font-size",
        "14",
        "--quiet",
    ]);
    for f in ["gains", "costs", "singular_values", "nash_gap"] {
        assert_eq!(png_size(&dir.join(format!("{f}.png"))), (480, 360), "{f}");
        assert!(
            svg(&dir.join(format!("{f}.svg"))).contains("font-size=\"14\""),
            "{f}"
        );
    }
    let gains = svg(&dir.join("gains.svg"));
    for t in [
        "u¹₋₁",
        "y₀,₂",
        "K¹₁(T)",
        "L²₁(T)",
        "selected T = 3",
        "settled from T = 10",
    ] {
        assert!(gains.contains(t), "gains.svg lacks {t:?}");
    }
    let costs = svg(&dir.join("costs.svg"));
    for t in ["J̃²(T)", "J²(x₁)", "(log scale)"] {
        assert!(costs.contains(t), "costs.svg lacks {t:?}");
    }
    // The singular values at lag + 1, the depth that decides the order.
    assert!(svg(&dir.join("singular_values.svg")).contains("H₃ (depth L = 3 = lag + 1)"));
    // ε(T) of the receding-horizon policies on the true system, each player's curve.
    let gap = svg(&dir.join("nash_gap.svg"));
    for t in ["ε¹(T)", "ε²(T)", "(log scale)"] {
        assert!(gap.contains(t), "nash_gap.svg lacks {t:?}");
    }
    // Nothing but the figures and the report.
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "costs.png",
            "costs.svg",
            "gains.png",
            "gains.svg",
            "nash_gap.png",
            "nash_gap.svg",
            "report.json",
            "singular_values.png",
            "singular_values.svg"
        ]
    );
}

#[test]
fn sweep_plot_takes_the_cost_scale_and_no_clip() {
    let dir = common::scratch("figures", "sweep");
    let out = dir.to_string_lossy().into_owned();
    ok(&[
        "sweep",
        &paper(),
        "--t-max",
        "12",
        "--plot",
        &out,
        "--cost-scale",
        "linear",
        "--no-clip",
        "--output",
        &dir.join("sweep.json").to_string_lossy(),
    ]);
    let costs = svg(&dir.join("costs.svg"));
    assert!(!costs.contains("(log scale)"));
    // The default PNG: 640 px wide at 192 dpi.
    assert_eq!(png_size(&dir.join("costs.png")).0, 1280);
}

#[test]
fn check_plot_draws_a_chosen_depth_computed_on_demand() {
    let dir = common::scratch("figures", "check");
    let out = dir.to_string_lossy().into_owned();
    ok(&[
        "check",
        &paper(),
        "--plot",
        &out,
        "--sv-depth",
        "5",
        // A shallow search for t_limit keeps the debug build quick.
        "--l-max",
        "8",
        "--output",
        &dir.join("check.json").to_string_lossy(),
    ]);
    let sv = svg(&dir.join("singular_values.svg"));
    assert!(sv.contains("H₅ (depth L = 5)"), "{sv}");
    assert!(sv.contains("r = 13 = mL + n"));
}

#[test]
fn bad_figure_flags_name_themselves() {
    let dir = common::scratch("figures", "bad");
    let out = dir.to_string_lossy().into_owned();
    let sweep = ["sweep", "--t-max", "3"];
    // A shallow search for t_limit keeps the debug build quick.
    let check = ["check", "--l-max", "8"];
    for (command, flag, value, message) in [
        (sweep, "--dpi", "5", "--dpi 5: must be between 24 and 1200"),
        (
            sweep,
            "--figure-width",
            "20",
            "--figure-width 20: must be between 100 and 10000 px",
        ),
        (
            sweep,
            "--font-size",
            "200",
            "--font-size 200: must be between 6 and 72 px",
        ),
        (check, "--sv-depth", "0", "--sv-depth 0:"),
    ] {
        let paper = paper();
        let mut args = vec![command[0], paper.as_str()];
        args.extend(&command[1..]);
        args.extend(["--plot", &out, flag, value]);
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(stderr.contains(message), "{args:?}: {stderr}");
    }
}

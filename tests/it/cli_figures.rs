//! `isac-planner figures` and `plan --plots` end to end (shared/spec/cli.md,
//! issue 8): every file is written, SVGs are XML with an `<svg>` root, PNGs
//! decode with rendered text, the power-versus-SNR CSV is non-decreasing in
//! the threshold (and proposed ≤ both baselines once those schemes exist),
//! and an infeasible sweep point is missing with a note, not a crash.

use std::path::Path;

use isac_planner::plan::Plan;

use crate::common::{fig3_path, run, temp_dir, Output};

/// The schemes the figures tests plan with (`--schemes`). Only `heuristic`
/// exists until issues 3/4 land; then set this to
/// "proposed,baseline1,baseline2" and [`check_power_table`] also checks
/// proposed ≤ both baselines at every point.
const SCHEMES: &str = "heuristic";

/// `[pre...] figures SCENARIO --out OUT --snr-db SNR [--schemes S]`.
fn figures(pre: &[&str], scenario: &Path, out: &Path, snr: &str, schemes: Option<&str>) -> Output {
    let mut args: Vec<std::ffi::OsString> = pre.iter().map(|s| s.into()).collect();
    args.extend([
        "figures".into(),
        scenario.as_os_str().to_owned(),
        "--out".into(),
        out.as_os_str().to_owned(),
        format!("--snr-db={snr}").into(),
    ]);
    if let Some(s) = schemes {
        args.extend(["--schemes".into(), s.into()]);
    }
    run(args)
}

const FIGURES: [(&str, &str, (u32, u32)); 3] = [
    ("fig3a-trajectories", "Fig. 3(a)", (1000, 800)),
    ("fig3b-speed", "Fig. 3(b)", (1000, 600)),
    ("fig3c-power-vs-snr", "Fig. 3(c)", (1000, 650)),
];

/// An SVG file: well-formed XML, `<svg>` root of the given size, a
/// `<text>` holding `title`, and drawn lines.
fn check_svg(path: &Path, title: &str, (w, h): (u32, u32)) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let doc = roxmltree::Document::parse(&text)
        .unwrap_or_else(|e| panic!("{} is not XML: {e}", path.display()));
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg", "{}", path.display());
    assert_eq!(root.attribute("width"), Some(w.to_string().as_str()));
    assert_eq!(root.attribute("height"), Some(h.to_string().as_str()));
    let texts: Vec<String> = root
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").to_string())
        .collect();
    assert!(
        texts.iter().any(|t| t.contains(title)),
        "{}: no <text> with {title:?} among {texts:?}",
        path.display()
    );
    assert!(
        root.descendants()
            .any(|n| n.has_tag_name("polyline") || n.has_tag_name("path")),
        "{}: no line drawn",
        path.display()
    );
    texts.join("\n")
}

/// A PNG file: decodes as 8-bit RGB of the given size, is not a flat
/// picture, and its title band (top 45 rows, middle 400 columns, where only
/// the caption is drawn) holds dark pixels, i.e. rendered text.
fn check_png(path: &Path, (w, h): (u32, u32)) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap_or_else(|e| panic!("{} is not a PNG: {e}", path.display()));
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("a PNG frame");
    assert_eq!((info.width, info.height), (w, h), "{}", path.display());
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    let px = |x: u32, y: u32| {
        let i = ((y * w + x) * 3) as usize;
        [buf[i], buf[i + 1], buf[i + 2]]
    };
    let mut colours = std::collections::HashSet::new();
    for y in (0..h).step_by(3) {
        for x in (0..w).step_by(3) {
            colours.insert(px(x, y));
        }
    }
    assert!(
        colours.len() > 20,
        "{}: only {} colours",
        path.display(),
        colours.len()
    );
    let band = (0..45).flat_map(|y| (300..700).map(move |x| (x, y)));
    let dark = band
        .filter(|&(x, y)| px(x, y).iter().all(|&c| c < 110))
        .count();
    // 400 × 45 = 18000 pixels; a 24 px title covers a few hundred to a few
    // thousand of them, a missing title none, a black band all.
    assert!(
        (100..9000).contains(&dark),
        "{}: {dark} dark pixels in the title band",
        path.display()
    );
}

/// The power-versus-SNR CSV: header and rows (threshold, power per scheme).
type PowerTable = (Vec<String>, Vec<(f64, Vec<Option<f64>>)>);

fn read_power_csv(path: &Path) -> PowerTable {
    let name = path.file_name().unwrap().to_string_lossy();
    assert!(
        name.contains("power") && name.contains("snr"),
        "cli.md: \"power\" and \"snr\" in the name: {name}"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .expect("a header")
        .split(',')
        .map(String::from)
        .collect();
    assert_eq!(header[0], "snr_db");
    let rows = lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), header.len(), "row {l:?}");
            let snr: f64 = cells[0].parse().expect("snr_db is a number");
            let p = cells[1..]
                .iter()
                .map(|c| (!c.is_empty()).then(|| c.parse::<f64>().expect("power in W")))
                .collect();
            (snr, p)
        })
        .collect();
    (header, rows)
}

/// Non-decreasing average power in the threshold for every scheme (over its
/// points with a plan); where the paper's three schemes are all columns,
/// proposed ≤ baseline1 and proposed ≤ baseline2 at every point.
fn check_power_table((header, rows): &PowerTable) {
    for w in rows.windows(2) {
        assert!(
            w[0].0 < w[1].0,
            "thresholds increase: {} {}",
            w[0].0,
            w[1].0
        );
    }
    for (s, scheme) in header[1..].iter().enumerate() {
        let col: Vec<(f64, f64)> = rows
            .iter()
            .filter_map(|(snr, p)| p[s].map(|v| (*snr, v)))
            .collect();
        for w in col.windows(2) {
            // Non-decreasing up to the solver's relative tolerance (1e-7):
            // points with the same hover schedule have the same optimum.
            assert!(
                w[1].1 >= w[0].1 * (1.0 - 1e-7),
                "{scheme}: {} W at {} dB < {} W at {} dB",
                w[1].1,
                w[1].0,
                w[0].1,
                w[0].0
            );
        }
    }
    let col = |name: &str| header.iter().position(|h| h == name).map(|i| i - 1);
    if let (Some(p), Some(b1), Some(b2)) = (col("proposed"), col("baseline1"), col("baseline2")) {
        for (snr, v) in rows {
            // Proposed has a plan at every point; a baseline may be out of
            // reach (baseline 1's longer path cannot fit 8 hover slots at
            // 12 dB) and is then missing, never a made-up value.
            let Some(p) = v[p] else {
                panic!("{snr} dB: proposed has a plan: {v:?}");
            };
            for b in [v[b1], v[b2]].into_iter().flatten() {
                assert!(
                    p <= b * (1.0 + 1e-9),
                    "{snr} dB: proposed {p} W vs a baseline's {b} W ({v:?})"
                );
            }
        }
    }
}

/// Every figure's SVG, PNG and CSV exist and are valid; returns the SVG texts.
fn check_all_figures(out: &Path) -> Vec<String> {
    FIGURES
        .iter()
        .map(|(name, title, size)| {
            for ext in ["svg", "png", "csv"] {
                let f = out.join(format!("{name}.{ext}"));
                assert!(f.is_file(), "{} is written", f.display());
            }
            check_png(&out.join(format!("{name}.png")), *size);
            check_svg(&out.join(format!("{name}.svg")), title, *size)
        })
        .collect()
}

#[test]
fn figures_fig3_writes_every_file_and_power_grows_with_the_threshold() {
    let dir = temp_dir();
    let out = dir.path().join("figs");
    let r = figures(&[], &fig3_path(), &out, "0:12:4", Some(SCHEMES));
    assert_eq!(r.code, 0, "stdout:\n{}\nstderr:\n{}", r.stdout, r.stderr);
    check_all_figures(&out);
    assert!(r.stdout.contains("fig3c-power-vs-snr.png"), "{}", r.stdout);

    let schemes: Vec<&str> = SCHEMES.split(',').collect();
    let table = read_power_csv(&out.join("fig3c-power-vs-snr.csv"));
    let mut header = vec!["snr_db"];
    header.extend(&schemes);
    assert_eq!(table.0, header);
    let snrs: Vec<f64> = table.1.iter().map(|r| r.0).collect();
    assert_eq!(snrs, vec![0.0, 4.0, 8.0, 12.0]);
    check_power_table(&table);

    // Every point's plan is written, states the CSV's number, and
    // `evaluate` accepts it against the scenario it was planned for.
    for (i, scheme) in schemes.iter().enumerate() {
        for (snr, p) in &table.1 {
            let power = p[i].unwrap_or_else(|| panic!("{scheme} at {snr} dB has a plan"));
            let plan_path = out.join(format!("sweep/plan-{scheme}-snr{snr}.json"));
            let plan = Plan::from_path(&plan_path).unwrap();
            assert_eq!(plan.scheme, *scheme);
            assert_eq!(plan.average_power_w, power, "{}", plan_path.display());
        }
        // 12 dB is met by hovering longer above each target than at 0 dB
        // (SNR 6.69 dB in one slot, 12 dB needs 4), which costs power.
        let (first, last) = (table.1[0].1[i].unwrap(), table.1[3].1[i].unwrap());
        assert!(
            last > first,
            "{scheme}: {last} W at 12 dB > {first} W at 0 dB"
        );
        let e = run([
            std::ffi::OsStr::new("evaluate"),
            out.join(format!("sweep/plan-{scheme}-snr8.json"))
                .as_os_str(),
            out.join("sweep/scenario-snr8.toml").as_os_str(),
        ]);
        assert_eq!(e.code, 0, "{}\n{}", e.stdout, e.stderr);
        let plan8 = Plan::from_path(&out.join(format!("sweep/plan-{scheme}-snr8.json"))).unwrap();
        assert!(plan8.targets.iter().all(|t| t.snr_db >= 8.0 - 1e-6));
        // (a)/(b)'s plan at the file's own 0 dB is the sweep's 0 dB plan.
        let as_is = Plan::from_path(&out.join(format!("plan-{scheme}.json"))).unwrap();
        assert_eq!(as_is.average_power_w, table.1[0].1[i].unwrap());
    }

    // (a)'s CSV: every trajectory point, hover rows, the markers.
    let traj = std::fs::read_to_string(out.join("fig3a-trajectories.csv")).unwrap();
    let rows: Vec<Vec<&str>> = traj.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows[0], ["series", "label", "n", "x_m", "y_m", "hovering"]);
    let reference = if schemes.contains(&"proposed") {
        "proposed"
    } else {
        schemes[0]
    };
    let no_targets = format!("{reference} without sensing targets");
    for series in schemes.iter().copied().chain([no_targets.as_str()]) {
        // q[0..N]: 56 points for N = 55 slots, from start to end.
        let pts: Vec<&Vec<&str>> = rows.iter().filter(|r| r[0] == series).collect();
        assert_eq!(pts.len(), 56, "{series}");
        assert_eq!(
            (pts[0][3], pts[0][4]),
            ("50", "250"),
            "{series} starts at q_I"
        );
        let (x, y): (f64, f64) = (pts[55][3].parse().unwrap(), pts[55][4].parse().unwrap());
        assert!((x - 450.0).hypot(y - 250.0) < 1e-6, "{series} ends at q_F");
    }
    for scheme in &schemes {
        for t in ["t1", "t2"] {
            assert!(
                rows.iter()
                    .any(|r| r[0] == *scheme && r[1] == t && r[5] == "1"),
                "{scheme} hovers above {t}"
            );
        }
    }
    assert!(!rows.iter().any(|r| r[0] == no_targets && r[5] == "1"));
    for (series, label, x, y) in [
        ("user", "u1", "150", "220"),
        ("user", "u2", "350", "220"),
        ("target", "t1", "150", "150"),
        ("target", "t2", "350", "150"),
        ("start", "q_I", "50", "250"),
        ("end", "q_F", "450", "250"),
    ] {
        assert!(
            rows.iter()
                .any(|r| r[..2] == [series, label] && r[3] == x && r[4] == y),
            "{series} {label}"
        );
    }

    // (b)'s CSV: a row per slot, a column per scheme, speeds within v_max.
    let speed = std::fs::read_to_string(out.join("fig3b-speed.csv")).unwrap();
    let mut lines = speed.lines();
    let mut header = vec!["n", "t_start_s", "t_end_s"];
    header.extend(&schemes);
    assert_eq!(lines.next().unwrap().split(',').collect::<Vec<_>>(), header);
    let body: Vec<&str> = lines.collect();
    assert_eq!(body.len(), 55);
    assert!(body[0].starts_with("1,0,1,"));
    for l in &body {
        for v in l.split(',').skip(3) {
            let v: f64 = v.parse().unwrap();
            assert!((0.0..=15.0 + 1e-9).contains(&v), "{l}");
        }
    }
}

#[test]
fn an_infeasible_sweep_point_is_missing_with_a_note_and_the_command_succeeds() {
    let dir = temp_dir();
    let out = dir.path();
    // A plan left by an earlier run for a point that now has none is removed.
    std::fs::create_dir_all(out.join("sweep")).unwrap();
    let stale = out.join("sweep/plan-heuristic-snr80.json");
    std::fs::write(&stale, "{}").unwrap();

    // 80 dB is out of reach: the best per-slot SNR that C3 and P_max allow
    // is 7.10 dB, and 5 slots add at most 7 dB.
    let r = figures(&["-q"], &fig3_path(), out, "0:80:80", Some("heuristic"));
    assert_eq!(r.code, 0, "stdout:\n{}\nstderr:\n{}", r.stdout, r.stderr);
    assert_eq!(r.stdout, "", "-q: nothing on stdout");
    assert!(
        r.stderr
            .contains("note: heuristic at SNR threshold 80 dB: no plan, drawn as missing: infeasible scenario: target t1"),
        "{}",
        r.stderr
    );
    assert_eq!(
        r.stderr.lines().count(),
        1,
        "one note, no progress bar with -q: {}",
        r.stderr
    );
    let svgs = check_all_figures(out);
    let table = read_power_csv(&out.join("fig3c-power-vs-snr.csv"));
    assert_eq!(table.0, ["snr_db", "heuristic"]);
    assert_eq!(table.1.len(), 2);
    assert_eq!(table.1[1], (80.0, vec![None]), "an empty cell at 80 dB");
    assert!(table.1[0].1[0].is_some_and(|p| p > 100.0));
    let csv = std::fs::read_to_string(out.join("fig3c-power-vs-snr.csv")).unwrap();
    assert!(csv.ends_with("\n80,\n"), "{csv}");
    check_power_table(&table);
    // (c) says so in its legend and its notes.
    assert!(
        svgs[2].contains("heuristic (1 point(s) missing"),
        "{}",
        svgs[2]
    );
    assert!(
        svgs[2].contains("heuristic: no plan at 80 dB (infeasible)"),
        "{}",
        svgs[2]
    );
    assert!(!stale.exists(), "the stale plan is removed");
    assert!(out.join("sweep/plan-heuristic-snr0.json").is_file());
    assert!(out.join("sweep/scenario-snr80.toml").is_file());
}

#[test]
fn figures_without_any_plan_fail_with_the_points_exit_code() {
    // Rates no beam within P_max reaches: no scheme, no point, no
    // trajectory without targets has a plan → exit 3 (infeasible).
    let dir = temp_dir();
    let text = std::fs::read_to_string(fig3_path())
        .unwrap()
        .replace("min_rate_bps_hz = 1.0", "min_rate_bps_hz = 40.0");
    let sc = dir.path().join("greedy.toml");
    std::fs::write(&sc, text).unwrap();
    let r = figures(
        &[],
        &sc,
        &dir.path().join("out"),
        "0:4:2",
        Some("heuristic"),
    );
    assert_eq!(r.code, 3, "stdout:\n{}\nstderr:\n{}", r.stdout, r.stderr);
    assert!(
        r.stderr.contains("error: infeasible scenario"),
        "{}",
        r.stderr
    );
    assert_eq!(
        r.stderr.matches("note: heuristic").count(),
        4,
        "{}",
        r.stderr
    );
    assert!(!dir.path().join("out/fig3c-power-vs-snr.csv").exists());
}

#[test]
fn bad_sweeps_and_schemes_are_bad_input() {
    let dir = temp_dir();
    for (snr, words) in [
        ("0:12", "is not FROM:TO:STEP"),
        ("0:12:0", "STEP in `0:12:0` must be > 0"),
        ("12:0:2", "TO in `12:0:2` must be >= FROM"),
        ("0:x:2", "TO `x`"),
    ] {
        let r = figures(&[], &fig3_path(), dir.path(), snr, Some("heuristic"));
        assert_eq!(r.code, 2, "{snr}: {}", r.stderr);
        assert!(r.stderr.contains(words), "{snr}: {}", r.stderr);
        assert!(r.stderr.contains("--snr-db"), "{snr}: {}", r.stderr);
    }
    let r = figures(&[], &fig3_path(), dir.path(), "0:4:2", Some("all"));
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("not all"), "{}", r.stderr);
    let r = figures(&[], &fig3_path(), dir.path(), "0:4:2", Some("fastest"));
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(!dir.path().join("fig3a-trajectories.svg").exists());
}

#[test]
fn help_documents_the_figures_flags() {
    let r = run(["figures", "--help"]);
    assert_eq!(r.code, 0);
    for flag in [
        "--out",
        "--snr-db",
        "FROM:TO:STEP",
        "--schemes",
        "0:12:2",
        "-q",
    ] {
        assert!(r.stdout.contains(flag), "{flag}: {}", r.stdout);
    }
    let r = run(["plan", "--help"]);
    assert!(r.stdout.contains("--plots"), "{}", r.stdout);
}

#[test]
fn plan_plots_draws_the_plan() {
    let dir = temp_dir();
    let r = run([
        std::ffi::OsStr::new("plan"),
        fig3_path().as_os_str(),
        std::ffi::OsStr::new("--out"),
        dir.path().as_os_str(),
        std::ffi::OsStr::new("--scheme"),
        std::ffi::OsStr::new("heuristic"),
        std::ffi::OsStr::new("--plots"),
    ]);
    assert_eq!(r.code, 0, "{}\n{}", r.stdout, r.stderr);
    for (name, title, size) in [
        (
            "plan-trajectory",
            "heuristic plan for paper-fig3: trajectory",
            (1000, 800),
        ),
        (
            "plan-speed-power",
            "heuristic plan: speed per slot",
            (1000, 900),
        ),
        (
            "plan-transmit-power",
            "heuristic plan: transmit power per slot",
            (1000, 550),
        ),
    ] {
        check_png(&dir.path().join(format!("{name}.png")), size);
        let svg = check_svg(&dir.path().join(format!("{name}.svg")), title, size);
        assert!(r.stdout.contains(&format!("{name}.svg")), "{}", r.stdout);
        if name == "plan-speed-power" {
            assert!(svg.contains("propulsion power per slot"), "{svg}");
        }
    }
    assert!(dir.path().join("plan.json").is_file());
}

/// The paper's comparison on the real schemes: every point filled, each
/// column non-decreasing, proposed ≤ both baselines.
#[test]
fn proposed_is_below_both_baselines_at_every_threshold() {
    let dir = temp_dir();
    // Default --schemes: the paper's three.
    // 0, 6, 12 dB: one and two hover slots per target, and a point where
    // baseline 1 is out of reach (drawn as missing).
    let r = figures(&[], &fig3_path(), dir.path(), "0:12:6", None);
    assert_eq!(r.code, 0, "stdout:\n{}\nstderr:\n{}", r.stdout, r.stderr);
    check_all_figures(dir.path());
    let table = read_power_csv(&dir.path().join("fig3c-power-vs-snr.csv"));
    assert_eq!(table.0, ["snr_db", "proposed", "baseline1", "baseline2"]);
    check_power_table(&table);
}

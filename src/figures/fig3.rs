//! The paper's Figure 3 from the tool's own plans: (a) trajectories,
//! (b) speed versus time, (c) average power versus the sensing SNR
//! threshold SNR_e^th (C4). Each as SVG, PNG and the CSV of its numbers.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::sweep::PowerSweep;
use super::{
    draw_legend, draw_mesh, hover_points, legend_only, num, path_points, scheme_color, speeds,
    with_notes, write_csv, write_svg_png, Chart, Draw, Run, StepPanel, StepSeries, FONT,
    NO_TARGETS_COLOR,
};
use crate::error::Result;
use crate::model::power::min_power_speed;
use crate::scenario::Scenario;

/// File name (without extension) of Fig. 3(a) in the output directory.
pub const TRAJECTORIES: &str = "fig3a-trajectories";
/// File name (without extension) of Fig. 3(b).
pub const SPEED: &str = "fig3b-speed";
/// The power-versus-SNR figure: "power" and "snr" in its name (shared/spec/cli.md).
pub const POWER_VS_SNR: &str = "fig3c-power-vs-snr";

/// Everything Figure 3 shows.
pub struct Fig3<'a> {
    /// The scenario as given (users, targets, start, end).
    pub scenario: &'a Scenario,
    /// One per scheme, at the scenario's own thresholds: (a) and (b).
    pub runs: Vec<Run<'a>>,
    /// The reference scheme on the scenario without targets: (a) only.
    pub no_targets: Run<'a>,
    /// (c).
    pub sweep: &'a PowerSweep,
}

/// Writes (a), (b), (c) into `dir` as `NAME.svg`, `NAME.png` and `NAME.csv`;
/// returns the paths written.
pub fn write_fig3(dir: &Path, fig: &Fig3) -> Result<Vec<PathBuf>> {
    let mut runs_a = fig.runs.clone();
    runs_a.push(fig.no_targets.clone());
    let traj = Trajectories {
        title: "Fig. 3(a): UAV trajectories".into(),
        scenario: fig.scenario,
        runs: runs_a,
        dashed_last: true,
    };
    let speed = Speed::new(fig);
    let power = PowerVsSnr { sweep: fig.sweep };
    let mut files = Vec::new();
    files.extend(write_svg_png(&traj, dir, TRAJECTORIES)?);
    files.extend(write_with_csv(dir, TRAJECTORIES, &traj.csv_records())?);
    files.extend(write_svg_png(&speed, dir, SPEED)?);
    files.extend(write_with_csv(dir, SPEED, &speed.csv_records())?);
    files.extend(write_svg_png(&power, dir, POWER_VS_SNR)?);
    files.extend(write_with_csv(dir, POWER_VS_SNR, &fig.sweep.csv_records())?);
    Ok(files)
}

fn write_with_csv(dir: &Path, name: &str, records: &[Vec<String>]) -> Result<Vec<PathBuf>> {
    let path = dir.join(format!("{name}.csv"));
    write_csv(&path, records)?;
    Ok(vec![path])
}

/// Why each run of a figure is missing, one note per missing run.
fn missing_notes(runs: &[Run]) -> Vec<String> {
    runs.iter()
        .filter_map(|r| {
            r.plan
                .as_ref()
                .err()
                .map(|w| format!("{}: no plan ({w})", r.label))
        })
        .collect()
}

/// A map of trajectories q\[0..N\] with users, targets, start, end and the
/// hover (sensing) points; Fig. 3(a) and the plan plot's map.
pub struct Trajectories<'a> {
    /// The caption.
    pub title: String,
    /// Users, targets, start and end.
    pub scenario: &'a Scenario,
    /// One trajectory per run, in the scheme colours.
    pub runs: Vec<Run<'a>>,
    /// Draw the last run dashed in grey (the "without sensing targets" one).
    pub dashed_last: bool,
}

impl Trajectories<'_> {
    fn color(&self, i: usize) -> RGBColor {
        if self.dashed_last && i + 1 == self.runs.len() {
            NO_TARGETS_COLOR
        } else {
            scheme_color(i)
        }
    }

    /// Rows `series,label,n,x_m,y_m,hovering`: every q\[n\] of every plan
    /// (label = the target sensed in slot n+1, which starts at q\[n\]), then
    /// the users, targets, start and end.
    pub fn csv_records(&self) -> Vec<Vec<String>> {
        let mut rows = vec![["series", "label", "n", "x_m", "y_m", "hovering"]
            .map(String::from)
            .to_vec()];
        for run in &self.runs {
            let Ok(plan) = run.plan else { continue };
            for (n, q) in path_points(plan).iter().enumerate() {
                let sensed = plan.slots.get(n).and_then(|s| s.sensing_target.clone());
                rows.push(vec![
                    run.label.clone(),
                    sensed.clone().unwrap_or_default(),
                    n.to_string(),
                    num(q.0),
                    num(q.1),
                    if sensed.is_some() { "1" } else { "0" }.into(),
                ]);
            }
        }
        let sc = self.scenario;
        let marker = |series: &str, label: &str, p: [f64; 2]| {
            vec![
                series.to_string(),
                label.to_string(),
                String::new(),
                num(p[0]),
                num(p[1]),
                String::new(),
            ]
        };
        rows.extend(sc.users.iter().map(|u| marker("user", &u.name, u.position)));
        rows.extend(
            sc.targets
                .iter()
                .map(|t| marker("target", &t.name, t.position)),
        );
        rows.push(marker("start", "q_I", sc.mission.start));
        rows.push(marker("end", "q_F", sc.mission.end));
        rows
    }

    /// Users (triangles), targets (crosses), start and end, named.
    fn draw_markers<'a, DB: DrawingBackend + 'a>(&self, chart: &mut Chart<'a, DB>) -> Result<()> {
        let sc = self.scenario;
        let label_style = TextStyle::from((FONT, 15)).color(&BLACK);
        let user_color = RGBColor(0, 90, 200);
        chart
            .draw_series(sc.users.iter().map(|u| {
                EmptyElement::at((u.position[0], u.position[1]))
                    + TriangleMarker::new((0, 0), 9, user_color.filled())
                    + Text::new(u.name.clone(), (10, -20), label_style.clone())
            }))?
            .label("users")
            .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 7, user_color.filled()));
        let target_color = RGBColor(200, 0, 0);
        chart
            .draw_series(sc.targets.iter().map(|t| {
                EmptyElement::at((t.position[0], t.position[1]))
                    + Cross::new((0, 0), 8, target_color.stroke_width(3))
                    + Text::new(t.name.clone(), (10, 6), label_style.clone())
            }))?
            .label("targets")
            .legend(move |(x, y)| Cross::new((x + 10, y), 6, target_color.stroke_width(3)));
        let start = sc.mission.start;
        let end = sc.mission.end;
        let green = RGBColor(0, 150, 0);
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((start[0], start[1]))
                    + Circle::new((0, 0), 8, green.filled())
                    + Text::new("start", (-18, 12), label_style.clone()),
            ))?
            .label("start q_I")
            .legend(move |(x, y)| Circle::new((x + 10, y), 6, green.filled()));
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((end[0], end[1]))
                    + Rectangle::new([(-7, -7), (7, 7)], BLACK.filled())
                    + Text::new("end", (-12, 12), label_style.clone()),
            ))?
            .label("end q_F")
            .legend(|(x, y)| Rectangle::new([(x + 5, y - 5), (x + 15, y + 5)], BLACK.filled()));
        Ok(())
    }

    /// Every point the map must show.
    fn all_points(&self) -> Vec<(f64, f64)> {
        let sc = self.scenario;
        let mut pts: Vec<(f64, f64)> = self
            .runs
            .iter()
            .filter_map(|r| r.plan.as_ref().ok())
            .flat_map(|p| path_points(p))
            .collect();
        pts.extend(
            sc.users
                .iter()
                .map(|u| u.position)
                .chain(sc.targets.iter().map(|t| t.position))
                .chain([sc.mission.start, sc.mission.end])
                .map(|p| (p[0], p[1])),
        );
        pts
    }
}

/// Data ranges around `pts` (8 % margin, at least 20 m) with equal metres
/// per pixel on both axes of a `w`×`h` pixel plot.
fn equal_aspect_ranges(pts: &[(f64, f64)], w: f64, h: f64) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = pts.iter().fold(
        (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ),
        |(a, b, c, d), p| (a.min(p.0), b.max(p.0), c.min(p.1), d.max(p.1)),
    );
    if !(x0.is_finite() && y0.is_finite()) {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let pad = 0.08 * (x1 - x0).max(y1 - y0).max(20.0);
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let mut half_w = (x1 - x0) / 2.0 + pad;
    let mut half_h = (y1 - y0) / 2.0 + pad;
    // metres per pixel equal: half_w / w = half_h / h.
    if half_w / w > half_h / h {
        half_h = half_w * h / w;
    } else {
        half_w = half_h * w / h;
    }
    ((cx - half_w, cx + half_w), (cy - half_h, cy + half_h))
}

impl Draw for Trajectories<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, 800)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let body = with_notes(root, &missing_notes(&self.runs))?;
        let (w, h) = body.dim_in_pixel();
        // Plot area: minus margins (2·12), y labels (70), x labels (45), caption (~40).
        let ((x0, x1), (y0, y1)) = equal_aspect_ranges(
            &self.all_points(),
            f64::from(w.saturating_sub(94).max(1)),
            f64::from(h.saturating_sub(109).max(1)),
        );
        let mut chart = ChartBuilder::on(&body)
            .caption(&self.title, (FONT, 24))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        draw_mesh(&mut chart, "x (m)", "y (m)")?;
        self.draw_markers(&mut chart)?;
        for (i, run) in self.runs.iter().enumerate() {
            let color = self.color(i);
            let plan = match &run.plan {
                Ok(p) => *p,
                Err(why) => {
                    legend_only(
                        &mut chart,
                        &format!("{}: missing ({why})", run.label),
                        color,
                    )?;
                    continue;
                }
            };
            let pts = path_points(plan);
            let style = color.stroke_width(2);
            let anno = if self.dashed_last && i + 1 == self.runs.len() {
                chart.draw_series(DashedLineSeries::new(pts.clone(), 10, 6, style))?
            } else {
                chart.draw_series(LineSeries::new(pts.clone(), style))?
            };
            anno.label(run.label.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
            if !(self.dashed_last && i + 1 == self.runs.len()) {
                // A dot per slot boundary q[n] shows the speed along the path.
                chart.draw_series(pts.iter().map(|&q| Circle::new(q, 2, color.filled())))?;
            }
            chart.draw_series(hover_points(plan).into_iter().flat_map(|q| {
                [
                    Circle::new(q, 8, color.filled()),
                    Circle::new(q, 8, BLACK.stroke_width(1)),
                ]
            }))?;
        }
        if self
            .runs
            .iter()
            .any(|r| r.plan.as_ref().is_ok_and(|p| !hover_points(p).is_empty()))
        {
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
                .label("hover (sensing) points")
                .legend(|(x, y)| Circle::new((x + 10, y), 7, BLACK.stroke_width(1)));
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)
    }
}

/// Fig. 3(b): |v\[n\]| of each scheme against time, with the speed that
/// minimises the propulsion power P(V) as a dashed line.
struct Speed {
    panel: StepPanel,
    notes: Vec<String>,
}

impl Speed {
    fn new(fig: &Fig3) -> Speed {
        let uav = &fig.scenario.uav;
        let (v_star, _) = min_power_speed(&uav.rotor, uav.v_max_mps);
        let series = fig
            .runs
            .iter()
            .enumerate()
            .map(|(i, r)| StepSeries {
                label: r.label.clone(),
                color: scheme_color(i),
                values: r.plan.as_ref().map(|p| speeds(p)).map_err(|e| e.clone()),
            })
            .collect();
        Speed {
            panel: StepPanel {
                title: "Fig. 3(b): UAV speed versus time".into(),
                y_desc: "speed |v[n]| (m/s)".into(),
                dt: fig.scenario.dt(),
                series,
                reference: Some((v_star, format!("min-power speed {v_star:.2} m/s"))),
                marked: None,
                from_zero: true,
            },
            notes: missing_notes(&fig.runs),
        }
    }

    /// Rows `n,t_start_s,t_end_s,<scheme>…`: |v\[n\]| in m/s; empty where a
    /// scheme has no plan.
    fn csv_records(&self) -> Vec<Vec<String>> {
        step_csv(&self.panel)
    }
}

/// The CSV of a [`StepPanel`]: `n,t_start_s,t_end_s` then a column per series.
pub(super) fn step_csv(panel: &StepPanel) -> Vec<Vec<String>> {
    let mut header: Vec<String> = ["n", "t_start_s", "t_end_s"].map(String::from).to_vec();
    header.extend(panel.series.iter().map(|s| s.label.clone()));
    let n_max = panel
        .series
        .iter()
        .filter_map(|s| s.values.as_ref().ok().map(Vec::len))
        .max()
        .unwrap_or(0);
    let mut rows = vec![header];
    for n in 1..=n_max {
        let mut row = vec![
            n.to_string(),
            num((n - 1) as f64 * panel.dt),
            num(n as f64 * panel.dt),
        ];
        row.extend(panel.series.iter().map(|s| match &s.values {
            Ok(v) => v.get(n - 1).map(|x| num(*x)).unwrap_or_default(),
            Err(_) => String::new(),
        }));
        rows.push(row);
    }
    rows
}

impl Draw for Speed {
    fn size(&self) -> (u32, u32) {
        (1000, 600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let body = with_notes(root, &self.notes)?;
        self.panel.draw(&body)
    }
}

/// Fig. 3(c): average power against SNR_e^th, a line per scheme through
/// its feasible points; a missing point is a cross on the bottom axis.
struct PowerVsSnr<'a> {
    sweep: &'a PowerSweep,
}

impl Draw for PowerVsSnr<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, 650)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let sw = self.sweep;
        let body = with_notes(root, &sw.notes())?;
        let (x0, x1) = sw
            .snr_db
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        let (x0, x1) = if x0.is_finite() { (x0, x1) } else { (0.0, 1.0) };
        let xpad = ((x1 - x0) * 0.05).max(0.5);
        let values = sw
            .average_power_w
            .iter()
            .flatten()
            .filter_map(|r| r.as_ref().ok());
        let (y0, y1) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &y| {
            (a.min(y), b.max(y))
        });
        let (y0, y1) = if y0.is_finite() { (y0, y1) } else { (0.0, 1.0) };
        let ypad = ((y1 - y0) * 0.1).max(0.5);
        let (y0, y1) = (y0 - ypad, y1 + ypad);
        let mut chart = ChartBuilder::on(&body)
            .caption(
                "Fig. 3(c): average power versus the minimum sensing SNR",
                (FONT, 22),
            )
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d((x0 - xpad)..(x1 + xpad), y0..y1)?;
        draw_mesh(
            &mut chart,
            "minimum sensing SNR SNR_e^th of every target (dB)",
            "average power (W)",
        )?;
        for (s, (scheme, col)) in sw.schemes.iter().zip(&sw.average_power_w).enumerate() {
            let color = scheme_color(s);
            let pts: Vec<Option<(f64, f64)>> = sw
                .snr_db
                .iter()
                .zip(col)
                .map(|(&x, r)| r.as_ref().ok().map(|&y| (x, y)))
                .collect();
            // Lines only between neighbouring points that both have a plan.
            for pair in pts.windows(2) {
                if let [Some(a), Some(b)] = pair {
                    chart.draw_series(LineSeries::new([*a, *b], color.stroke_width(2)))?;
                }
            }
            let n_missing = pts.iter().filter(|p| p.is_none()).count();
            let label = if n_missing == 0 {
                scheme.clone()
            } else {
                format!("{scheme} ({n_missing} point(s) missing: ×)")
            };
            chart
                .draw_series(
                    pts.iter()
                        .flatten()
                        .map(|&p| Circle::new(p, 5, color.filled())),
                )?
                .label(label)
                .legend(move |(x, y)| {
                    EmptyElement::at((x + 10, y))
                        + PathElement::new(vec![(-10, 0), (10, 0)], color.stroke_width(2))
                        + Circle::new((0, 0), 4, color.filled())
                });
            let missing = sw
                .snr_db
                .iter()
                .zip(&pts)
                .filter(|(_, p)| p.is_none())
                .map(|(&x, _)| Cross::new((x, y0), 7, color.stroke_width(2)));
            chart.draw_series(missing)?;
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_aspect_pads_the_short_side() {
        // Points spanning 400 m × 100 m around (250, 200) on an 800×400 px
        // plot: pad = 0.08·400 = 32 m; half-width 200+32 = 232 m (0.29 m/px),
        // half-height 50+32 = 82 m (0.205 m/px) raised to 232·400/800 = 116 m.
        // x: 250 ± 232 = [18, 482]; y: 200 ± 116 = [84, 316].
        let ((x0, x1), (y0, y1)) =
            equal_aspect_ranges(&[(50.0, 150.0), (450.0, 250.0)], 800.0, 400.0);
        assert!((x0 - 18.0).abs() < 1e-9 && (x1 - 482.0).abs() < 1e-9);
        assert!((y0 - 84.0).abs() < 1e-9 && (y1 - 316.0).abs() < 1e-9);
        assert!(((x1 - x0) / 800.0 - (y1 - y0) / 400.0).abs() < 1e-12);
    }

    #[test]
    fn step_csv_has_a_row_per_slot_and_empty_cells_for_missing_series() {
        // δt = 0.5 s, two slots: slot n spans [(n−1)·0.5, n·0.5].
        let panel = StepPanel {
            title: String::new(),
            y_desc: String::new(),
            dt: 0.5,
            series: vec![
                StepSeries {
                    label: "proposed".into(),
                    color: scheme_color(0),
                    values: Ok(vec![10.25, 0.0]),
                },
                StepSeries {
                    label: "baseline1".into(),
                    color: scheme_color(1),
                    values: Err("infeasible".into()),
                },
            ],
            reference: None,
            marked: None,
            from_zero: true,
        };
        let text = String::from_utf8(super::super::csv_bytes(&step_csv(&panel)).unwrap()).unwrap();
        assert_eq!(
            text,
            "n,t_start_s,t_end_s,proposed,baseline1\n1,0,0.5,10.25,\n2,0.5,1,0,\n"
        );
    }
}

//! The certified lower bound end to end: `plan` writes `lower_bound_w` and
//! `gap_to_bound` into every plan and prints them, `evaluate` recomputes and
//! checks them, and a plan without them (plan-format.md does not list them)
//! is still accepted.

use std::path::Path;

use crate::common::{fig3_path, run, temp_dir, Output};

fn plan_fig3(dir: &Path) -> (Output, serde_json::Value) {
    let out = run([
        "plan".as_ref(),
        fig3_path().as_os_str(),
        "--out".as_ref(),
        dir.as_os_str(),
        "--scheme".as_ref(),
        "heuristic".as_ref(),
    ]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let text = std::fs::read_to_string(dir.join("plan.json")).expect("plan.json");
    (out, serde_json::from_str(&text).expect("json"))
}

fn evaluate(plan: &Path) -> Output {
    run([
        "evaluate".as_ref(),
        plan.as_os_str(),
        fig3_path().as_os_str(),
    ])
}

#[test]
fn plan_carries_the_bound_and_prints_it() {
    let dir = temp_dir();
    let (out, v) = plan_fig3(dir.path());
    let avg = v["average_power_w"].as_f64().expect("average");
    let bound = v["lower_bound_w"]
        .as_f64()
        .expect("lower_bound_w is written");
    let gap = v["gap_to_bound"].as_f64().expect("gap_to_bound is written");
    // README: bound 129.636 W under the heuristic plan's 129.847 W (P2
    // beams; 129.851 W with maximum-ratio beams), gap 0.16 %.
    assert!(bound <= avg, "{bound} > {avg}");
    assert!((bound - 129.636).abs() < 0.002, "{bound}");
    assert!((gap - (avg - bound) / bound).abs() < 1e-12, "{gap}");
    assert!(gap > 0.0 && gap < 0.002, "{gap}");
    let stdout = &out.stdout;
    let want = format!("lower bound {bound:.3} W: {:.2} % above it", 100.0 * gap);
    assert!(stdout.contains(&want), "{want} in\n{stdout}");
    let ev = evaluate(&dir.path().join("plan.json"));
    assert_eq!(ev.code, 0);
    assert!(ev.stdout.contains("lower bound 129.63"));
}

#[test]
fn evaluate_rejects_a_wrong_bound_and_accepts_none() {
    let dir = temp_dir();
    let (_, mut v) = plan_fig3(dir.path());
    let path = dir.path().join("edited.json");

    // A bound stated 1 W too high is a mismatched figure: exit 1.
    let bound = v["lower_bound_w"].as_f64().expect("bound");
    v["lower_bound_w"] = serde_json::json!(bound + 1.0);
    std::fs::write(&path, serde_json::to_string(&v).expect("json")).expect("write");
    let ev = evaluate(&path);
    assert_eq!(ev.code, 1);
    let stdout = &ev.stdout;
    assert!(stdout.contains("lower_bound_w: stated"), "{stdout}");

    // So is a wrong gap.
    v["lower_bound_w"] = serde_json::json!(bound);
    v["gap_to_bound"] = serde_json::json!(0.5);
    std::fs::write(&path, serde_json::to_string(&v).expect("json")).expect("write");
    let ev = evaluate(&path);
    assert_eq!(ev.code, 1);
    assert!(ev.stdout.contains("gap_to_bound: stated"));

    // A plan as plan-format.md lists it, without the two keys, is accepted.
    let obj = v.as_object_mut().expect("object");
    obj.remove("lower_bound_w");
    obj.remove("gap_to_bound");
    std::fs::write(&path, serde_json::to_string(&v).expect("json")).expect("write");
    let ev = evaluate(&path);
    assert_eq!(ev.code, 0, "{}", ev.stdout);
}

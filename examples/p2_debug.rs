use isac_planner::optimize::beamforming::{solve_p2, P2Options};
use isac_planner::optimize::heuristic::{heuristic_decision, Via};
use isac_planner::scenario::Scenario;
fn main() {
    let path = std::env::args()
        .nth(1)
        .unwrap_or("missions/paper-fig3.toml".into());
    let sc = Scenario::from_path(std::path::Path::new(&path)).unwrap();
    let via = if std::env::var("VIAUSERS").is_ok() {
        Via::UsersAndTargets
    } else {
        Via::Targets
    };
    let d = heuristic_decision(&sc, via).unwrap();
    let t = std::time::Instant::now();
    let mut o = P2Options::default();
    if let Ok(t) = std::env::var("TOL") {
        o.settings.tolerance = t.parse().unwrap();
    }
    match solve_p2(&sc, &d, &o) {
        Ok(r) => {
            for x in &r.rounds {
                println!("{:?}", x);
            }
            println!(
                "raw {} worst {} psd {} secs {}",
                r.raw_rank_one_worst_ratio, r.rank_one_worst_ratio, r.n_psd_cones, r.seconds
            );
            println!("sensing {:?}", r.decision.sensing);
            let (plan, ev) =
                isac_planner::evaluate::finish_plan(&sc, "heuristic", &r.decision).unwrap();
            println!(
                "avg {} tx {} feasible {} viol {:?}",
                plan.average_power_w,
                plan.transmit_power_w,
                ev.feasible(),
                plan.violations
            );
            let (hp, _) = isac_planner::evaluate::finish_plan(&sc, "heuristic", &d).unwrap();
            println!("MRT avg {} tx {}", hp.average_power_w, hp.transmit_power_w);
            for (n, ws) in r.covariances.iter().enumerate() {
                let v: Vec<String> = ws
                    .iter()
                    .map(|w| {
                        let (_, q) = isac_planner::optimize::beamforming::principal_beam(w);
                        let tr: f64 = (0..w.nrows()).map(|i| w[(i, i)].re).sum();
                        format!("{:.4}/{:.3e}", q, tr)
                    })
                    .collect();
                println!("slot {} {:?}", n + 1, v);
            }
        }
        Err(e) => println!("ERR {e}"),
    }
    println!("{:?}", t.elapsed());
}

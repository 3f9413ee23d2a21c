use isac_planner::model::power::propulsion_power;
use isac_planner::optimize::conic::SolveSettings;
use isac_planner::optimize::heuristic::{heuristic_decision, Via};
use isac_planner::optimize::trajectory::{build_p4, decision_of};
use isac_planner::scenario::Scenario;
fn main() {
    let sc = Scenario::from_path(std::path::Path::new("missions/paper-fig3.toml")).unwrap();
    let d = heuristic_decision(&sc, Via::Targets).unwrap();
    let (p, vars) = build_p4(&sc, &d, 50.0);
    let sol = p.solve("P4", &SolveSettings::default()).unwrap();
    let nd = decision_of(&d, &vars, &sol.x);
    let sp = |v: [f64; 2]| (v[0] * v[0] + v[1] * v[1]).sqrt();
    let mut a = 0.0;
    let mut b = 0.0;
    for i in 0..d.velocities.len() {
        let (s0, s1) = (sp(d.velocities[i]), sp(nd.velocities[i]));
        a += propulsion_power(&sc.uav.rotor, s0);
        b += propulsion_power(&sc.uav.rotor, s1);
        println!(
            "{i} {:.3} {:.3}  y={:.4} t={:.4}",
            s0, s1, sol.x[vars.y[i]], sol.x[vars.t[i]]
        );
    }
    println!("old {} new {} obj {:?}", a / 55.0, b / 55.0, sol.objective);
}

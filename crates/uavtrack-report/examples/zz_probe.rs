use uavtrack::search::planners::BeamPlanner;
use uavtrack::search::beam::BeamSettings;
use uavtrack::planners::{self, PlannerConfig};
use uavtrack::sim::{MonteCarloSettings, SimSettings, monte_carlo};
use uavtrack_report::experiments::{paper_problem, resolution::with_actions};
fn main() {
    let base = paper_problem(6).unwrap();
    let s = MonteCarloSettings { runs: 10, sim: SimSettings { steps: 100, warm_start: true }, seed: 1, threads: 0 };
    let ms = planners::build(&PlannerConfig { solver: "multistart".into(), algorithm: "pqn".into(), ..Default::default() }).unwrap();
    for (fixed, label) in [(true, "ms fixed"), (false, "ms")] {
        let p = with_actions(&base, 1, 6, fixed);
        let r = monte_carlo(&p, ms.as_ref(), &s, &|_| {}).unwrap();
        println!("{label}: err {:.3} plan {:?} wall {:?}", r.average_error(), r.mean_plan_time(), r.wall_time);
    }
    for k in [16usize, 64] {
        let b = BeamPlanner { settings: BeamSettings { k, ..Default::default() } };
        for (m, n) in [(1, 6), (1, 24), (1, 48), (3, 6), (3, 12), (3, 24), (5, 24)] {
            let p = with_actions(&base, m, n, false);
            let r = monte_carlo(&p, &b, &s, &|_| {}).unwrap();
            println!("beam{k} M={m} N={n}: err {:.3} plan {:?} wall {:?}", r.average_error(), r.mean_plan_time(), r.wall_time);
        }
    }
}

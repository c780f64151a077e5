// Tuning harness (not committed): aware vs footprint-blind on a scenario file.
use rayon::prelude::*;
use uavtrack::model::sensor::SensorParams;
use uavtrack::{PlanOutcome, Planner};
use uavtrack::sim::{simulate, SimSettings};
use uavtrack::{Plan, Problem, Scenario};

struct Blind(Box<dyn Planner>);
impl Planner for Blind {
    fn name(&self) -> String { "blind".into() }
    fn plan(&mut self, p: &Problem, warm: Option<&Plan>) -> uavtrack::Result<PlanOutcome> {
        let mut q = p.clone();
        for u in &mut q.uavs {
            let s = u.sensor;
            u.sensor = SensorParams { footprint: Default::default(), detection_probability: 1.0, clutter_rate: 0.0, ..s };
        }
        self.0.plan(&q, warm)
    }
    fn fresh(&self) -> Box<dyn Planner> { Box::new(Blind(self.0.fresh())) }
}

struct Arcs;
impl Planner for Arcs {
    fn name(&self) -> String { "arcs".into() }
    fn plan(&mut self, p: &Problem, warm: Option<&Plan>) -> uavtrack::Result<PlanOutcome> {
        let t = std::time::Instant::now();
        let mut obj = uavtrack::NboObjective::new(p);
        let h = p.horizon;
        let n = p.uavs.len();
        let lv = |m: f64, k: usize| -> Vec<f64> { (0..k).map(|i| -m + 2.0 * m * i as f64 / (k - 1) as f64).collect() };
        let mut best: Option<(f64, Plan)> = None;
        let mut consider = |pl: Plan, obj: &mut uavtrack::NboObjective| {
            let v = obj.value(&pl.to_flat(), uavtrack::Parametrization::Controls);
            if best.as_ref().is_none_or(|b| v < b.0) { best = Some((v, pl)); }
        };
        if let Some(w) = warm { consider(w.clone(), &mut obj); }
        // per-UAV candidate sequences; joint = product (n<=2)
        let cands: Vec<Vec<Vec<uavtrack::model::Control>>> = p.uavs.iter().map(|u| {
            let banks = lv(u.limits.bank_max, 7);
            let accs = lv(u.limits.accel_max, 3);
            let mut v = Vec::new();
            for &a in &accs { for &b1 in &banks { for &b2 in &banks { for k in 1..=h {
                if b1 == b2 && k < h { continue; }
                v.push((0..h).map(|i| uavtrack::model::Control { accel: a, bank: if i < k { b1 } else { b2 } }).collect());
            }}}}
            v
        }).collect();
        if n == 1 {
            for c in &cands[0] { consider(Plan { controls: vec![c.clone()] }, &mut obj); }
        } else {
            // coordinate descent: start with zeros for uav1, best uav0, then best uav1, repeat
            let mut cur: Vec<Vec<uavtrack::model::Control>> = warm.map(|w| w.controls.clone()).unwrap_or_else(|| Plan::zeros(p).controls);
            for _ in 0..2 { for j in 0..n {
                let mut bj: Option<(f64, Vec<uavtrack::model::Control>)> = None;
                for c in &cands[j] { let mut pl = cur.clone(); pl[j] = c.clone();
                    let v = obj.value(&Plan { controls: pl }.to_flat(), uavtrack::Parametrization::Controls);
                    if bj.as_ref().is_none_or(|b| v < b.0) { bj = Some((v, c.clone())); } }
                cur[j] = bj.unwrap().1;
            }}
            consider(Plan { controls: cur }, &mut obj);
        }
        let (v, plan) = best.unwrap();
        Ok(PlanOutcome { solver: "arcs".into(), plan, objective: v, status: uavtrack::SolveStatus::Converged, precompute_time: Default::default(), solve_time: t.elapsed(), stats: Default::default() })
    }
    fn fresh(&self) -> Box<dyn Planner> { Box::new(Arcs) }
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let sc = Scenario::from_toml_str(&std::fs::read_to_string(&a[1]).unwrap()).unwrap();
    let runs: usize = a[2].parse().unwrap();
    let steps: usize = a[3].parse().unwrap();
    let starts: u64 = a.get(4).map(|s| s.parse().unwrap()).unwrap_or(10);
    let solver = a.get(5).cloned().unwrap_or("multistart".into());
    let k: u64 = a.get(6).map(|s| s.parse().unwrap()).unwrap_or(16);
    let problem = sc.problem;
    let mk = || -> Box<dyn Planner> { if solver == "arcs" { return Box::new(Arcs); } uavtrack::planner::PlannerOptions { starts: Some(starts), seed: Some(1), k: Some(k), ..Default::default() }.settings(&solver).unwrap().build().unwrap() };
    let sim = SimSettings { steps, ..SimSettings::default() };
    for blind in [false, true] {
        let t = std::time::Instant::now();
        let res: Vec<(f64, f64, usize)> = (0..runs).into_par_iter().map(|r| {
            let mut p: Box<dyn Planner> = if blind { Box::new(Blind(mk())) } else { mk() };
            let res = simulate(&problem, p.as_mut(), &sim, 1, r).unwrap();
            let me = res.mean_error();
            let fin = res.records.last().unwrap().mean_error();
            // coverage share: count steps where each target inside footprint (truth)
            let mut cov = 0;
            for rec in res.records.iter().skip(1) {
                for (j, u) in rec.uavs.iter().enumerate() {
                    for t in &rec.targets {
                        let d = nalgebra::Vector2::new(t.truth[0] - u.x, t.truth[1] - u.y);
                        if problem.uavs[j].sensor.footprint.covers(d, u.heading) { cov += 1; }
                    }
                }
            }
            if r == 0 {
                let ch = uavtrack_report::experiments::environment::environment_chart(if blind {"blind"} else {"aware"}, &problem.environment, &res, ((-200.0, 600.0), (-250.0, 250.0)), steps);
                ch.render(std::path::Path::new(&format!("/tmp/cam/traj_{}", if blind {"blind"} else {"aware"}))).unwrap();
            }
            (me, fin, cov)
        }).collect();
        let n = runs as f64;
        let m = res.iter().map(|r| r.0).sum::<f64>() / n;
        let f = res.iter().map(|r| r.1).sum::<f64>() / n;
        let c = res.iter().map(|r| r.2).sum::<usize>() as f64 / n / (steps * problem.targets.len() * problem.uavs.len()) as f64;
        let per: Vec<String> = res.iter().map(|r| format!("{:.1}", r.0)).collect();
        println!("{}: mean {m:.2} final {f:.2} covered {c:.2} [{}] {:.1}s", if blind {"blind"} else {"aware"}, per.join(" "), t.elapsed().as_secs_f64());
    }
}

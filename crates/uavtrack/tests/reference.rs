//! J against reference values computed outside this crate (filterpy's
//! Kalman filter; see `tests/data/README.md` for their origin and the
//! command that regenerates them).

use serde_json::Value;
use uavtrack::{NboObjective, Parametrization, Plan, Scenario};

#[test]
fn objective_matches_independent_reference_values() {
    let text = include_str!("data/reference_objective.json");
    let cases: Vec<Value> = serde_json::from_str(text).unwrap();
    assert!(cases.len() >= 20);
    let mut worst = 0.0f64;
    for case in &cases {
        let name = case["name"].as_str().unwrap();
        let scenario = Scenario::from_toml_str(case["scenario_toml"].as_str().unwrap())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let plan =
            Plan::from_json_value(&serde_json::json!({"controls": case["controls"]})).unwrap();
        plan.validate(&scenario.problem)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut obj = NboObjective::new(&scenario.problem);
        let j = obj.value(&plan.to_flat(), Parametrization::Controls);
        let want = case["objective"].as_f64().unwrap();
        let rel = ((j - want) / want).abs();
        worst = worst.max(rel);
        assert!(
            rel <= 1e-11,
            "{name}: J = {j}, reference {want} (relative {rel:e})"
        );
        let steps: Vec<f64> = case["step_costs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(steps.len(), obj.step_costs().len(), "{name}");
        for (k, (a, b)) in obj.step_costs().iter().zip(&steps).enumerate() {
            assert!(
                ((a - b) / b).abs() <= 1e-11,
                "{name}: step {}: {a} vs {b}",
                k + 1
            );
        }
    }
    eprintln!("worst relative deviation: {worst:e}");
}

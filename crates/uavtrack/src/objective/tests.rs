use super::*;
use crate::scenario::Scenario;
use proptest::prelude::*;

fn central_diff(
    obj: &mut NboObjective,
    x: &[f64],
    param: Parametrization,
    i: usize,
    h: f64,
) -> f64 {
    let mut xp = x.to_vec();
    let mut xm = x.to_vec();
    xp[i] += h;
    xm[i] -= h;
    (obj.value(&xp, param) - obj.value(&xm, param)) / (2.0 * h)
}

#[test]
fn paper_zero_plan_is_finite_and_positive() {
    let s = Scenario::preset("paper").unwrap();
    let mut obj = NboObjective::new(&s.problem);
    let x = vec![0.0; obj.dim()];
    let j = obj.value(&x, Parametrization::Controls);
    assert!(j.is_finite() && j > 0.0);
    let sum: f64 = obj.step_costs().iter().sum();
    assert!((sum - j).abs() <= 1e-12 * j);
}

#[test]
fn speeds_and_controls_agree_inside_the_envelope() {
    let s = Scenario::preset("team").unwrap();
    let mut obj = NboObjective::new(&s.problem);
    let n = obj.dim();
    let u: Vec<f64> = (0..n)
        .map(|i| if i % 2 == 0 { 0.7 } else { 0.02 })
        .collect();
    let mut z = vec![0.0; n];
    obj.controls_to_speeds(&u, &mut z);
    let ju = obj.value(&u, Parametrization::Controls);
    let jz = obj.value(&z, Parametrization::Speeds);
    assert!((ju - jz).abs() <= 1e-12 * ju, "{ju} vs {jz}");
}

/// Scenario with `nu` UAVs and `nt` targets built from a seed vector.
fn random_problem(nu: usize, nt: usize, h: usize, kind: &str, r: &[f64]) -> Problem {
    let mut text = format!(
        "name = \"rnd\"\ndt = {}\nhorizon = {h}\n[objective]\nkind = \"{kind}\"\n",
        0.5 + r[0]
    );
    for j in 0..nu {
        let o = 1 + 6 * j;
        text += &format!(
            "[[uav]]\nx = {}\ny = {}\nspeed = {}\nheading_deg = {}\naltitude = {}\nspeed_min = 5.0\nspeed_max = 20.0\naccel_max = 3.0\nbank_max_deg = 30.0\n",
            200.0 * r[o] - 100.0,
            200.0 * r[o + 1] - 100.0,
            6.0 + 12.0 * r[o + 2],
            360.0 * r[o + 3],
            20.0 + 80.0 * r[o + 4]
        );
    }
    for i in 0..nt {
        let o = 20 + 6 * i;
        text += &format!(
            "[[target]]\nx = {}\ny = {}\nvx = {}\nvy = {}\nprocess_noise = {}\npos_std = {}\nvel_std = 2.0\n",
            250.0 * r[o] - 125.0,
            250.0 * r[o + 1] - 125.0,
            4.0 * r[o + 2] - 2.0,
            4.0 * r[o + 3] - 2.0,
            r[o + 4],
            3.0 + 20.0 * r[o + 5]
        );
    }
    Scenario::from_toml_str(&text).unwrap().problem
}

/// Controls well inside the box from `xs` (the speed clamp kept away from
/// its kinks by a small acceleration scale; the clamp is tested
/// separately), in the speeds parametrisation when `speeds`.
fn interior_point(obj: &NboObjective, xs: &[f64], speeds: bool) -> (Vec<f64>, Parametrization) {
    let n = obj.dim();
    let mut x: Vec<f64> = (0..n)
        .map(|i| {
            if i % 2 == 0 {
                0.3 * xs[i]
            } else {
                0.45 * xs[i]
            }
        })
        .collect();
    if speeds {
        let u = x.clone();
        obj.controls_to_speeds(&u, &mut x);
        (x, Parametrization::Speeds)
    } else {
        (x, Parametrization::Controls)
    }
}

/// Every component of the adjoint gradient `g` (of value `j`) at `x`
/// against central differences, to `rel` of the largest component plus
/// `1e-7 |j|`.
fn check_gradient(
    obj: &mut NboObjective,
    x: &[f64],
    param: Parametrization,
    g: &[f64],
    j: f64,
    rel: f64,
) -> Result<(), TestCaseError> {
    let scale = g.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-8);
    for (i, &gi) in g.iter().enumerate() {
        let fd = central_diff(obj, x, param, i, 1e-6);
        prop_assert!(
            (fd - gi).abs() <= rel * scale + 1e-7 * j.abs(),
            "component {i}: adjoint {gi} vs fd {fd} (scale {scale})"
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// ∇J from the adjoint equals central finite differences (both
    /// parametrisations, several UAVs and targets, both objective kinds).
    #[test]
    fn gradient_matches_finite_differences(
        nu in 1usize..=3, nt in 1usize..=3, h in 1usize..=12, position in any::<bool>(),
        r in proptest::collection::vec(0.0f64..1.0, 40),
        xs in proptest::collection::vec(-1.0f64..1.0, 72),
        speeds in any::<bool>(),
    ) {
        let p = random_problem(nu, nt, h, if position { "position" } else { "trace" }, &r);
        let mut obj = NboObjective::new(&p);
        let n = obj.dim();
        let (x, param) = interior_point(&obj, &xs, speeds);
        let mut g = vec![0.0; n];
        let j = obj.value_and_gradient(&x, param, &mut g);
        prop_assert!(j.is_finite());
        check_gradient(&mut obj, &x, param, &g, j, 1e-5)?;
    }

    /// The same with wind, and with an occluder that hides target 0 from
    /// every UAV at every step (visibility constant, so the exact J is
    /// smooth there): the wind is a constant drift, the adjoint unchanged;
    /// the blocked target contributes no sensor term to ∇J.
    #[test]
    fn gradient_matches_finite_differences_with_wind_and_occlusion(
        nu in 1usize..=2, nt in 1usize..=3, h in 1usize..=8, occlude in any::<bool>(),
        r in proptest::collection::vec(0.0f64..1.0, 40),
        xs in proptest::collection::vec(-1.0f64..1.0, 48),
        speeds in any::<bool>(),
    ) {
        let p = random_problem(nu, nt, h, "trace", &r);
        let mut env = crate::model::environment::Environment {
            wind: nalgebra::Vector2::new(8.0 * r[38] - 4.0, 8.0 * r[39] - 4.0),
            ..Default::default()
        };
        if occlude {
            let t = &p.targets[0].mean;
            env.obstacles.push(crate::model::environment::Obstacle {
                center: nalgebra::Vector2::new(t[0], t[1]),
                radius: 60.0,
                no_fly: false,
                occludes: true,
            });
        }
        let p = p.with_environment(env).unwrap();
        let mut obj = NboObjective::new(&p);
        let n = obj.dim();
        let (x, param) = interior_point(&obj, &xs, speeds);
        let mut g = vec![0.0; n];
        let j = obj.value_and_gradient(&x, param, &mut g);
        prop_assert!(j.is_finite());
        // The wind moves the UAVs: J differs from the calm problem's.
        let mut calm = NboObjective::new(&random_problem(nu, nt, h, "trace", &r));
        let windless = r[38] == 0.5 && r[39] == 0.5;
        prop_assert!(calm.value(&x, param) != j || windless);
        check_gradient(&mut obj, &x, param, &g, j, 1e-5)?;
    }

    /// Posterior covariances stay symmetric positive definite over long
    /// horizons.
    #[test]
    fn covariances_stay_spd(
        nu in 1usize..=2, nt in 1usize..=3,
        r in proptest::collection::vec(0.0f64..1.0, 40),
        xs in proptest::collection::vec(-1.0f64..1.0, 800),
    ) {
        let h = 200;
        let p = random_problem(nu, nt, h, "trace", &r);
        let mut obj = NboObjective::new(&p);
        let n = obj.dim();
        let x: Vec<f64> = (0..n).map(|i| xs[i % xs.len()] * if i % 2 == 0 { 3.0 } else { 0.5 }).collect();
        let j = obj.value(&x, Parametrization::Controls);
        prop_assert!(j.is_finite());
        for i in 0..nt {
            for k in 1..=h {
                let c = obj.posterior(i, k);
                prop_assert!((c - c.transpose()).abs().max() == 0.0);
                let chol = c.cholesky();
                prop_assert!(chol.is_some(), "P[{i}][{k}] not positive definite: {c}");
            }
        }
    }
}

/// Where the clamp binds, the adjoint gives the one-sided derivative
/// that the finite difference on the inner side sees.
#[test]
fn gradient_where_the_clamp_binds() {
    let s = Scenario::preset("paper").unwrap();
    let mut obj = NboObjective::new(&s.problem);
    let n = obj.dim();
    // Full acceleration: speed saturates at 15 m/s after one step.
    let x: Vec<f64> = (0..n)
        .map(|i| if i % 2 == 0 { 5.0 } else { 0.03 })
        .collect();
    let mut g = vec![0.0; n];
    obj.value_and_gradient(&x, Parametrization::Controls, &mut g);
    // a_1..: clamp binds (V already 15): derivative is exactly 0.
    for k in 1..10 {
        assert_eq!(g[2 * k], 0.0);
    }
    // Banks are unaffected by the clamp: compare with FD.
    for k in 0..10 {
        let fd = central_diff(&mut obj, &x, Parametrization::Controls, 2 * k + 1, 1e-6);
        assert!((fd - g[2 * k + 1]).abs() <= 1e-5 * fd.abs().max(1.0));
    }
}

/// `random_problem` in an environment with two occluding discs near the
/// targets' and UAVs' paths (one also no-fly), a third no-fly disc and a
/// separation, all drawn from `r`; `None` when the start is infeasible.
fn environment_problem(nu: usize, nt: usize, h: usize, r: &[f64]) -> Option<Problem> {
    use crate::model::environment::{Environment, Obstacle};
    let p = random_problem(nu, nt, h, "trace", r);
    let t = p.targets[0].mean;
    let u = p.uavs[0].state;
    let disc = |x: f64, y: f64, radius: f64, no_fly: bool, occludes: bool| Obstacle {
        center: nalgebra::Vector2::new(x, y),
        radius,
        no_fly,
        occludes,
    };
    let env = Environment {
        wind: nalgebra::Vector2::new(4.0 * r[30] - 2.0, 4.0 * r[31] - 2.0),
        obstacles: vec![
            // Midway between UAV 0 and target 0: often blocks, sometimes not.
            disc(
                0.5 * (t[0] + u.x) + 20.0 * r[32],
                0.5 * (t[1] + u.y) + 20.0 * r[33],
                5.0 + 20.0 * r[34],
                false,
                true,
            ),
            disc(
                t[0] + 40.0 * r[35] - 20.0,
                t[1] + 40.0,
                10.0 + 10.0 * r[36],
                true,
                true,
            ),
            disc(u.x + 60.0, u.y - 60.0 * r[37], 8.0, true, false),
        ],
        min_separation: if nu > 1 { 1.0 + 5.0 * r[38] } else { 0.0 },
    };
    p.with_environment(env).ok()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// The working objective of the continuous solvers — smoothed
    /// occlusion and the augmented-Lagrangian penalty of the no-fly discs
    /// and the separation, with wind — has the adjoint gradient of central
    /// finite differences.
    #[test]
    fn working_objective_gradient_matches_finite_differences(
        nu in 1usize..=3, nt in 1usize..=2, h in 1usize..=8,
        r in proptest::collection::vec(0.0f64..1.0, 40),
        xs in proptest::collection::vec(-1.0f64..1.0, 48),
        lam in proptest::collection::vec(0.0f64..3.0, 64),
        width in 2.0f64..30.0, rho in 0.01f64..10.0, speeds in any::<bool>(),
    ) {
        let p = environment_problem(nu, nt, h, &r);
        prop_assume!(p.is_some());
        let p = p.unwrap();
        let mut obj = NboObjective::new(&p);
        let n = obj.dim();
        let nc = obj.constraints().len();
        obj.set_smoothing(Some(1.0 / width));
        obj.set_penalty(Some(constraints::Penalty {
            rho,
            margin: 0.5,
            lambda: (0..nc).map(|c| lam[c % lam.len()]).collect(),
        }));
        let (x, param) = interior_point(&obj, &xs, speeds);
        let mut g = vec![0.0; n];
        let j = obj.value_and_gradient(&x, param, &mut g);
        prop_assert!(j.is_finite());
        // The working objective is not the exact J (unless nothing binds).
        let exact = obj.exact_value(&x, param);
        prop_assert!(exact.is_finite());
        check_gradient(&mut obj, &x, param, &g, j, 2e-5)?;
    }

    /// Sharpening the smoothing recovers the exact J wherever no line of
    /// sight grazes an occluder, and the penalty vanishes at a feasible
    /// plan with zero multipliers (beyond the margin).
    #[test]
    fn smoothed_objective_tends_to_the_exact_one(
        nu in 1usize..=2, nt in 1usize..=2, h in 1usize..=6,
        r in proptest::collection::vec(0.0f64..1.0, 40),
        xs in proptest::collection::vec(-1.0f64..1.0, 24),
    ) {
        let p = environment_problem(nu, nt, h, &r);
        prop_assume!(p.is_some());
        let p = p.unwrap();
        let mut obj = NboObjective::new(&p);
        let n = obj.dim();
        let x: Vec<f64> = (0..n).map(|i| 0.3 * xs[i]).collect();
        let exact = obj.value(&x, Parametrization::Controls);
        let env = &p.environment;
        // The smallest line-of-sight clearance |dist − r| over every pair.
        let mut min_graze = f64::INFINITY;
        for j in 0..p.uavs.len() {
            let tr = obj.trajectory(j).to_vec();
            for i in 0..p.targets.len() {
                let tp = p.nominal_positions(i);
                for k in 0..h {
                    let a = nalgebra::Vector2::new(tr[k + 1].x, tr[k + 1].y);
                    for o in env.obstacles.iter().filter(|o| o.occludes) {
                        let d = crate::model::environment::segment_distance(a, tp[k], o.center);
                        min_graze = min_graze.min((d - o.radius).abs());
                    }
                }
            }
        }
        prop_assume!(min_graze > 0.5);
        obj.set_smoothing(Some(200.0));
        let smooth = obj.value(&x, Parametrization::Controls);
        prop_assert!((smooth - exact).abs() <= 1e-9 * exact, "{smooth} vs {exact}");
        prop_assert_eq!(obj.exact_value(&x, Parametrization::Controls), exact);
        obj.set_smoothing(None);
        let nc = obj.constraints().len();
        obj.set_penalty(Some(constraints::Penalty { rho: 10.0, margin: 0.0, lambda: vec![0.0; nc] }));
        let with_pen = obj.value(&x, Parametrization::Controls);
        if obj.last_violation() == 0.0 {
            prop_assert_eq!(with_pen, exact);
        } else {
            prop_assert!(with_pen > exact);
        }
    }
}

/// `p` with every sensor's detection probability set to `pd` (spec §10).
fn with_detection(mut p: Problem, pd: f64) -> Problem {
    for u in &mut p.uavs {
        u.sensor.detection_probability = pd;
    }
    p
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Spec §10: a covering sensor of detection probability `Pd` adds the
    /// information `Pd R⁻¹`, the same as a sensor of covariance `R / Pd`:
    /// with every standard deviation scaled by `1/√Pd`. Also the exact
    /// objective's gradient with `Pd < 1` against finite differences.
    #[test]
    fn detection_probability_scales_the_information(
        nu in 1usize..=3, nt in 1usize..=2, h in 1usize..=8,
        r in proptest::collection::vec(0.0f64..1.0, 40),
        xs in proptest::collection::vec(-1.0f64..1.0, 48),
        pd in 0.05f64..1.0,
    ) {
        let p = random_problem(nu, nt, h, "trace", &r);
        let mut scaled = p.clone();
        let k = 1.0 / pd.sqrt();
        for u in &mut scaled.uavs {
            u.sensor.range_noise *= k;
            u.sensor.bearing_noise *= k;
            u.sensor.floor *= k;
        }
        let mut a = NboObjective::new(&with_detection(p, pd));
        let mut b = NboObjective::new(&scaled);
        let (x, param) = interior_point(&a, &xs, false);
        let (ja, jb) = (a.value(&x, param), b.value(&x, param));
        prop_assert!((ja - jb).abs() <= 1e-10 * jb, "{ja} vs {jb}");
        let mut g = vec![0.0; a.dim()];
        let j = a.value_and_gradient(&x, param, &mut g);
        check_gradient(&mut a, &x, param, &g, j, 1e-5)?;
    }
}

/// A sensor whose footprint covers nothing adds nothing: `J` is that of
/// the prior predictions alone, whatever the plan; and one whose range
/// covers everything the horizon can reach is the sensor without limits.
#[test]
fn footprints_that_cover_nothing_or_everything() {
    let p = Scenario::preset("team").unwrap().problem;
    let x: Vec<f64> = (0..2 * p.horizon * p.uavs.len())
        .map(|i| if i % 2 == 0 { 0.0 } else { 0.03 })
        .collect();
    let j_free = NboObjective::new(&p).value(&x, Parametrization::Controls);
    // Blind: a 1 mm range.
    let mut blind = p.clone();
    for u in &mut blind.uavs {
        u.sensor.footprint.max_range = 1e-3;
    }
    let j_blind = NboObjective::new(&blind).value(&x, Parametrization::Controls);
    let mut prior = 0.0;
    for (i, t) in p.targets.iter().enumerate() {
        let model = p.target_model(i);
        let mut c = crate::filter::Sym4::from_matrix(&t.cov);
        for _ in 0..p.horizon {
            c = model.predict(&c);
            prior += c.cost(p.objective);
        }
    }
    assert!(
        (j_blind - prior).abs() <= 1e-12 * prior,
        "{j_blind} vs {prior}"
    );
    assert!(j_blind > j_free);
    // Covering everything: a range far beyond the scene, a full circle.
    let mut wide = p.clone();
    for u in &mut wide.uavs {
        u.sensor.footprint.max_range = 1e6;
        u.sensor.footprint.fov = std::f64::consts::TAU;
    }
    assert_eq!(
        NboObjective::new(&wide).value(&x, Parametrization::Controls),
        j_free
    );
    // A sector looking backwards from UAVs that fly away from the targets
    // sees less than the full circle, and a sector is never better.
    let mut sector = p.clone();
    for u in &mut sector.uavs {
        u.sensor.footprint.fov = 60f64.to_radians();
        u.sensor.footprint.fov_center = std::f64::consts::PI;
    }
    let j_sector = NboObjective::new(&sector).value(&x, Parametrization::Controls);
    assert!(j_sector >= j_free && j_sector <= j_blind);
}

/// The coverage test of spec §10 on hand cases: the range and the edges
/// of the sector are inside; the axis turns with the heading and with
/// `fov_center`.
#[test]
fn footprint_coverage_hand_cases() {
    use crate::model::Footprint;
    use nalgebra::Vector2;
    let deg = f64::to_radians;
    let f = Footprint {
        max_range: 100.0,
        fov: deg(90.0),
        fov_center: 0.0,
    };
    let v = Vector2::new;
    assert!(f.covers(v(100.0, 0.0), 0.0));
    assert!(!f.covers(v(100.0 + 1e-9, 0.0), 0.0));
    assert!(f.covers(v(50.0, 49.0), 0.0));
    assert!(!f.covers(v(50.0, 51.0), 0.0));
    assert!(!f.covers(v(-10.0, 0.0), 0.0));
    // Heading 90 deg (north): a target to the north is ahead.
    assert!(f.covers(v(0.0, 80.0), deg(90.0)));
    assert!(!f.covers(v(80.0, 0.0), deg(90.0)));
    // Looking left of a UAV heading east.
    let left = Footprint {
        fov_center: deg(90.0),
        ..f
    };
    assert!(left.covers(v(0.0, 80.0), 0.0));
    assert!(!left.covers(v(80.0, 0.0), 0.0));
    // Wrapping: the axis at 350 deg + 20 deg = 10 deg.
    let wrap = Footprint {
        fov_center: deg(20.0),
        fov: deg(30.0),
        ..f
    };
    assert!(wrap.covers(v(50.0, 50.0 * deg(20.0).tan()), deg(350.0)));
    assert!(!wrap.covers(v(50.0, -50.0 * deg(10.0).tan()), deg(350.0)));
    // A target directly below is at bearing 0.
    assert!(f.covers(v(0.0, 0.0), deg(123.0)));
    // Behind, exactly opposite the axis: bearing π (the wrap is (−π, π]).
    assert_eq!(f.relative_bearing(v(-1.0, -0.0), 0.0), std::f64::consts::PI);
    let full = Footprint {
        max_range: 100.0,
        ..Footprint::default()
    };
    assert!(full.covers(v(-70.0, -70.0), 1.0) && !full.covers(v(-71.0, -71.0), 1.0));
}

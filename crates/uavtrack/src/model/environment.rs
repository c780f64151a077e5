//! The environment around the UAVs (spec §9): constant wind, ground discs
//! that block the line of sight or forbid airspace, and a minimum separation
//! between UAVs.
//!
//! * **Wind** `w = (w_x, w_y)` (m/s) drifts the UAVs: the ground position
//!   moves with air velocity plus wind, `p' = p + (V (cos θ, sin θ) + w) T`.
//! * **Occlusion.** UAV `j` at ground position `a` sees a target at `b` when
//!   the segment `[a, b]` keeps at least the radius `r` away from the centre
//!   `c` of every occluding disc: `dist(c, [a, b]) ≥ r`
//!   ([`Environment::sees`]). A blocked pair adds no information.
//! * **Constraints (on the whole path).** Within a step every UAV moves at
//!   constant ground velocity, so UAV `j` flies the segment
//!   `[p_j, p_j']` from its position at the start of the step to the one at
//!   its end. The segment is clear of a no-fly disc when
//!   `dist(c, [p_j, p_j']) ≥ r`; two UAVs keep their closest approach during
//!   the step, `min over τ ∈ [0, 1] of |(p_j − p_l) + τ (Δ_j − Δ_l)|` with
//!   `Δ_j = p_j' − p_j` (the distance from the origin to the segment
//!   `[p_j − p_l, p_j' − p_l']`), at least `d_min`. The *violation* of a step
//!   is the largest shortfall `r − dist` or `d_min − closest approach`, or 0
//!   when every constraint holds ([`Environment::violation`]).
//!
//! The comparisons are the spec's, in plain floating point: a line of sight
//! that grazes a disc (distance equal to the radius) is clear.

use nalgebra::Vector2;

/// One disc on the ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obstacle {
    /// Centre (m).
    pub center: Vector2<f64>,
    /// Radius (m), > 0.
    pub radius: f64,
    /// UAVs must stay outside (`|p − c| ≥ radius`).
    pub no_fly: bool,
    /// It blocks the line of sight.
    pub occludes: bool,
}

/// Wind, obstacles and separation of a scenario. The default is the empty
/// environment of spec §1–8: no wind, no obstacle, no separation.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Environment {
    /// Constant wind (m/s).
    pub wind: Vector2<f64>,
    /// Obstacles, in scenario order.
    pub obstacles: Vec<Obstacle>,
    /// Minimum distance between every pair of UAVs (m); 0: none.
    pub min_separation: f64,
}

/// The point of the segment `[a, b]` nearest to `c`: its parameter
/// `t ∈ [0, 1]` (`q = a + t (b − a)`) and the offset `q − c`.
#[inline]
pub(crate) fn nearest_on_segment(
    a: Vector2<f64>,
    b: Vector2<f64>,
    c: Vector2<f64>,
) -> (f64, Vector2<f64>) {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((c - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (t, a + ab * t - c)
}

/// Distance from `c` to the segment `[a, b]`.
#[inline]
pub fn segment_distance(a: Vector2<f64>, b: Vector2<f64>, c: Vector2<f64>) -> f64 {
    nearest_on_segment(a, b, c).1.norm()
}

/// Distance `d` from `c` to the segment `[a, b]` and its gradient with
/// respect to the end `a`, `∂d/∂a = (1 − t) (q − c) / d`, where
/// `q = a + t (b − a)` is the point of the segment nearest to `c`
/// (`t ∈ [0, 1]`). (Moving `a` by `δ` moves the point of parameter `t` by
/// `(1 − t) δ`; the nearest point's own motion is of second order.) The
/// gradient is taken as zero where `d = 0`, where it does not exist.
#[inline]
pub fn segment_distance_grad(
    a: Vector2<f64>,
    b: Vector2<f64>,
    c: Vector2<f64>,
) -> (f64, Vector2<f64>) {
    let (t, qc) = nearest_on_segment(a, b, c);
    let d = qc.norm();
    let grad = if d > 0.0 {
        qc * ((1.0 - t) / d)
    } else {
        Vector2::zeros()
    };
    (d, grad)
}

/// Closest approach during one step of two UAVs moving linearly from `a0`
/// to `a1` and from `b0` to `b1` over the same time:
/// `min over τ ∈ [0, 1] of |(a0 − b0) + τ ((a1 − a0) − (b1 − b0))|`, the
/// distance from the origin to the segment `[a0 − b0, a1 − b1]`.
#[inline]
pub fn closest_approach(
    a0: Vector2<f64>,
    a1: Vector2<f64>,
    b0: Vector2<f64>,
    b1: Vector2<f64>,
) -> f64 {
    segment_distance(a0 - b0, a1 - b1, Vector2::zeros())
}

/// Distance `d` from `c` to the segment `[a, b]` and its gradients with
/// respect to both ends, `∂d/∂a = (1 − t) u` and `∂d/∂b = t u`, where
/// `q = a + t (b − a)` is the point of the segment nearest to `c` and
/// `u = (q − c) / d`. The distance is piecewise smooth: these are its
/// derivatives wherever it is differentiable (`d > 0`; the nearest point's
/// own motion is of second order), one-sided ones at `t ∈ {0, 1}` where the
/// nearest point leaves an end. Where `d = 0` the direction `u` is taken as
/// `(1, 0)` (a fixed direction, as for coincident points).
#[inline]
pub fn segment_distance_grads(
    a: Vector2<f64>,
    b: Vector2<f64>,
    c: Vector2<f64>,
) -> (f64, Vector2<f64>, Vector2<f64>) {
    let (t, qc) = nearest_on_segment(a, b, c);
    let d = qc.norm();
    let u = if d > 0.0 {
        qc / d
    } else {
        Vector2::new(1.0, 0.0)
    };
    (d, u * (1.0 - t), u * t)
}

impl Environment {
    /// Whether there is no wind, no obstacle and no separation.
    pub fn is_empty(&self) -> bool {
        self.wind == Vector2::zeros() && self.obstacles.is_empty() && self.min_separation == 0.0
    }

    /// Whether any obstacle occludes.
    pub fn has_occluders(&self) -> bool {
        self.obstacles.iter().any(|o| o.occludes)
    }

    /// Whether the scenario constrains positions (a no-fly disc or a
    /// separation).
    pub fn has_constraints(&self) -> bool {
        self.min_separation > 0.0 || self.obstacles.iter().any(|o| o.no_fly)
    }

    /// Whether a UAV at `uav` sees a target at `target`.
    #[inline]
    pub fn sees(&self, uav: Vector2<f64>, target: Vector2<f64>) -> bool {
        self.obstacles
            .iter()
            .filter(|o| o.occludes)
            .all(|o| segment_distance(uav, target, o.center) >= o.radius)
    }

    /// Line-of-sight clearance `min_o dist(c_o, [uav, target]) − r_o` over
    /// the occluders (m; negative when blocked), or `None` without
    /// occluders.
    pub fn sight_clearance(&self, uav: Vector2<f64>, target: Vector2<f64>) -> Option<f64> {
        self.obstacles
            .iter()
            .filter(|o| o.occludes)
            .map(|o| segment_distance(uav, target, o.center) - o.radius)
            .reduce(f64::min)
    }

    /// Clearance `min over no-fly discs of |p − c| − r` (m; negative inside
    /// a disc) of one position, or `None` without no-fly discs.
    pub fn clearance(&self, p: Vector2<f64>) -> Option<f64> {
        self.path_clearance(p, p)
    }

    /// Clearance of the segment `[a, b]` flown in one step:
    /// `min over no-fly discs of dist(c, [a, b]) − r` (m; negative where the
    /// segment enters a disc), or `None` without no-fly discs.
    pub fn path_clearance(&self, a: Vector2<f64>, b: Vector2<f64>) -> Option<f64> {
        self.obstacles
            .iter()
            .filter(|o| o.no_fly)
            .map(|o| segment_distance(a, b, o.center) - o.radius)
            .reduce(f64::min)
    }

    /// Separation margin of one step, from the UAV positions `from` at its
    /// start to `to` at its end: `min over pairs of` their
    /// [`closest_approach`] `− min_separation` (m), or `None` without a
    /// separation constraint or with one UAV. With `from == to`, the margin
    /// of the positions themselves.
    pub fn separation_margin(&self, from: &[Vector2<f64>], to: &[Vector2<f64>]) -> Option<f64> {
        debug_assert_eq!(from.len(), to.len());
        if self.min_separation <= 0.0 || from.len() < 2 {
            return None;
        }
        let mut m = f64::INFINITY;
        for j in 0..from.len() {
            for l in j + 1..from.len() {
                let d = closest_approach(from[j], to[j], from[l], to[l]);
                m = m.min(d - self.min_separation);
            }
        }
        Some(m)
    }

    /// Violation of one step (spec §9), from the UAV positions `from` at
    /// its start to `to` at its end: the largest of
    /// `r − dist(c, [p_j, p_j'])` (no-fly discs) and
    /// `d_min − closest approach` (pairs), or 0 when every constraint
    /// holds.
    pub fn violation(&self, from: &[Vector2<f64>], to: &[Vector2<f64>]) -> f64 {
        debug_assert_eq!(from.len(), to.len());
        let mut v: f64 = 0.0;
        for (a, b) in from.iter().zip(to) {
            if let Some(c) = self.path_clearance(*a, *b) {
                v = v.max(-c);
            }
        }
        if let Some(m) = self.separation_margin(from, to) {
            v = v.max(-m);
        }
        v
    }

    /// The first constraint the positions violate, as `(uav, what)` for a
    /// message: `what` names the obstacle (`obstacle[i]`) or the other UAV
    /// of the pair (`uav[l]`).
    pub fn first_violation(&self, uavs: &[Vector2<f64>]) -> Option<(usize, String)> {
        for (j, p) in uavs.iter().enumerate() {
            for (i, o) in self.obstacles.iter().enumerate() {
                if o.no_fly && (p - o.center).norm() < o.radius {
                    return Some((j, format!("obstacle[{i}]")));
                }
            }
        }
        if self.min_separation > 0.0 {
            for j in 0..uavs.len() {
                for l in j + 1..uavs.len() {
                    if (uavs[j] - uavs[l]).norm() < self.min_separation {
                        return Some((j, format!("uav[{l}]")));
                    }
                }
            }
        }
        None
    }
}

/// Smoothed visibility of a line of sight with clearance `s` (m):
/// `σ(β s) = 1 / (1 + e^{−β s})` and its derivative `β σ (1 − σ)`.
///
/// The gradient-based solvers weight each measurement's information by it
/// so that they can find detours around an occluder; `β` (1/m) sharpens
/// towards the exact 0/1 visibility of [`Environment::sees`]. Every
/// reported objective uses the exact visibility.
#[inline]
pub fn smooth_visibility(s: f64, beta: f64) -> (f64, f64) {
    // (Above `SMOOTH_VISIBILITY_ONE` the result is (1, 0) to the last bit.)
    let z = beta * s;
    // Both branches are exact; each avoids overflow of exp for large |z|.
    let sig = if z >= 0.0 {
        1.0 / (1.0 + (-z).exp())
    } else {
        let e = z.exp();
        e / (1.0 + e)
    };
    (sig, beta * sig * (1.0 - sig))
}

/// The `z = β s` above which [`smooth_visibility`] is exactly `(1, 0)`:
/// `e^{−37} < 2⁻⁵³`, so `1 + e^{−z}` rounds to 1. A product of visibility
/// factors may skip such factors without changing a bit.
pub const SMOOTH_VISIBILITY_ONE: f64 = 37.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_visibility_is_exactly_one_above_its_threshold() {
        for &beta in &[0.1, 0.4, 1.6, 1e3] {
            for k in 0..200 {
                let s = SMOOTH_VISIBILITY_ONE / beta * (1.0 + 1e-15 + k as f64 * 1e-3);
                assert!(beta * s > SMOOTH_VISIBILITY_ONE);
                assert_eq!(
                    smooth_visibility(s, beta),
                    (1.0, 0.0),
                    "s = {s}, beta = {beta}"
                );
            }
        }
        // Just below it the factor is not yet 1.
        assert!(smooth_visibility(30.0, 1.0).0 < 1.0);
    }

    fn v(x: f64, y: f64) -> Vector2<f64> {
        Vector2::new(x, y)
    }

    fn disc(x: f64, y: f64, r: f64, no_fly: bool, occludes: bool) -> Obstacle {
        Obstacle {
            center: v(x, y),
            radius: r,
            no_fly,
            occludes,
        }
    }

    #[test]
    fn segment_distance_cases() {
        // Perpendicular foot inside the segment.
        assert_eq!(
            segment_distance(v(0.0, 0.0), v(10.0, 0.0), v(5.0, 3.0)),
            3.0
        );
        // Foot beyond the ends: distance to the nearer end.
        assert_eq!(
            segment_distance(v(0.0, 0.0), v(10.0, 0.0), v(13.0, 4.0)),
            5.0
        );
        assert_eq!(
            segment_distance(v(0.0, 0.0), v(10.0, 0.0), v(-3.0, -4.0)),
            5.0
        );
        // Degenerate segment (UAV over the target).
        assert_eq!(segment_distance(v(1.0, 1.0), v(1.0, 1.0), v(4.0, 5.0)), 5.0);
    }

    #[test]
    fn occlusion_follows_the_spec() {
        let env = Environment {
            obstacles: vec![
                disc(50.0, 0.0, 10.0, false, true),
                disc(0.0, 80.0, 10.0, true, false),
            ],
            ..Default::default()
        };
        assert!(!env.sees(v(0.0, 0.0), v(100.0, 0.0)));
        assert!(env.sees(v(0.0, 0.0), v(100.0, 30.0)));
        // Grazing (distance = radius) is clear.
        assert!(env.sees(v(0.0, 10.0), v(100.0, 10.0)));
        // Target short of the disc: the segment ends before it.
        assert!(env.sees(v(0.0, 0.0), v(35.0, 0.0)));
        // A no-fly disc that does not occlude never blocks.
        assert!(env.sees(v(0.0, 0.0), v(0.0, 160.0)));
        assert_eq!(env.sight_clearance(v(0.0, 0.0), v(100.0, 0.0)), Some(-10.0));
    }

    #[test]
    fn clearance_separation_and_violation() {
        let env = Environment {
            obstacles: vec![
                disc(0.0, 0.0, 10.0, true, true),
                disc(100.0, 0.0, 5.0, false, true),
            ],
            min_separation: 30.0,
            ..Default::default()
        };
        // Only no-fly discs count for clearance.
        assert_eq!(env.clearance(v(96.0, 0.0)), Some(86.0));
        assert_eq!(env.clearance(v(6.0, 8.0)), Some(0.0));
        let ps = [v(6.0, 0.0), v(6.0, 20.0)];
        assert_eq!(env.separation_margin(&ps, &ps), Some(-10.0));
        // max(10 − 6, 30 − 20) = 10.
        assert_eq!(env.violation(&ps, &ps), 10.0);
        assert_eq!(env.first_violation(&ps), Some((0, "obstacle[0]".into())));
        let ok = [v(50.0, 0.0), v(50.0, 40.0)];
        assert_eq!(env.violation(&ok, &ok), 0.0);
        assert_eq!(env.first_violation(&ok), None);
        assert!(Environment::default().is_empty());
        assert_eq!(Environment::default().violation(&ps, &ps), 0.0);
    }

    #[test]
    fn a_segment_between_clear_samples_can_cut_a_disc() {
        let env = Environment {
            obstacles: vec![disc(0.0, 0.0, 10.0, true, false)],
            ..Default::default()
        };
        // Both ends 12.5 m from the centre, the segment passes 7.5 m away.
        let (a, b) = (v(-10.0, 7.5), v(10.0, 7.5));
        assert_eq!(env.clearance(a), Some(2.5));
        assert_eq!(env.clearance(b), Some(2.5));
        assert_eq!(env.path_clearance(a, b), Some(-2.5));
        assert_eq!(env.violation(&[a], &[b]), 2.5);
        // The same flight, shifted clear of the disc.
        let (a, b) = (v(-10.0, 12.0), v(10.0, 12.0));
        assert_eq!(env.path_clearance(a, b), Some(2.0));
        assert_eq!(env.violation(&[a], &[b]), 0.0);
        // An occluder that is not no-fly constrains nothing.
        let occ = Environment {
            obstacles: vec![disc(0.0, 0.0, 10.0, false, true)],
            ..Default::default()
        };
        assert_eq!(occ.path_clearance(v(-20.0, 0.0), v(20.0, 0.0)), None);
        assert_eq!(occ.violation(&[v(-20.0, 0.0)], &[v(20.0, 0.0)]), 0.0);
    }

    #[test]
    fn two_uavs_crossing_between_samples_break_the_separation() {
        let env = Environment {
            min_separation: 10.0,
            ..Default::default()
        };
        // UAV 0 flies east, UAV 1 west, 2 m apart in y: sqrt(1604) m apart at
        // both samples, 2 m apart halfway.
        let from = [v(-20.0, 0.0), v(20.0, 2.0)];
        let to = [v(20.0, 0.0), v(-20.0, 2.0)];
        assert_eq!(
            env.separation_margin(&from, &from).unwrap(),
            1604.0f64.sqrt() - 10.0
        );
        assert_eq!(
            env.separation_margin(&to, &to).unwrap(),
            (1604.0f64).sqrt() - 10.0
        );
        assert_eq!(closest_approach(from[0], to[0], from[1], to[1]), 2.0);
        assert_eq!(env.separation_margin(&from, &to), Some(-8.0));
        assert_eq!(env.violation(&from, &to), 8.0);
        // Flying in parallel keeps the distance.
        let to = [v(20.0, 0.0), v(60.0, 2.0)];
        assert_eq!(
            closest_approach(from[0], to[0], from[1], to[1]),
            (1604.0f64).sqrt()
        );
        // Closest approach at an end of the step: moving apart.
        let to = [v(-30.0, 0.0), v(30.0, 2.0)];
        assert_eq!(
            closest_approach(from[0], to[0], from[1], to[1]),
            (1604.0f64).sqrt()
        );
        // One UAV alone has no separation.
        assert_eq!(env.separation_margin(&from[..1], &to[..1]), None);
    }

    #[test]
    fn segment_distance_grads_match_finite_differences() {
        let cases = [
            // Nearest point inside the segment.
            (v(-10.0, 7.5), v(10.0, 3.0), v(0.5, -1.0)),
            // Nearest point at the end a, and at the end b.
            (v(-10.0, 7.5), v(10.0, 3.0), v(-14.0, 2.0)),
            (v(-10.0, 7.5), v(10.0, 3.0), v(13.0, 9.0)),
            // A degenerate segment (a point).
            (v(3.0, 4.0), v(3.0, 4.0), v(0.0, 0.0)),
        ];
        let h = 1e-6;
        for (a, b, c) in cases {
            let (d, ga, gb) = segment_distance_grads(a, b, c);
            assert_eq!(d, segment_distance(a, b, c));
            assert!((ga - segment_distance_grad(a, b, c).1).norm() < 1e-15);
            for (end, g) in [(0, ga), (1, gb)] {
                for axis in 0..2 {
                    let mut e = Vector2::zeros();
                    e[axis] = h;
                    let (ap, am, bp, bm) = if end == 0 {
                        (a + e, a - e, b, b)
                    } else {
                        (a, a, b + e, b - e)
                    };
                    let fd =
                        (segment_distance(ap, bp, c) - segment_distance(am, bm, c)) / (2.0 * h);
                    if a == b {
                        // A point: moving either end moves it only halfway
                        // in the limit; the gradient of the whole point is
                        // the sum.
                        let sum = (segment_distance(a + e, b + e, c)
                            - segment_distance(a - e, b - e, c))
                            / (2.0 * h);
                        assert!(
                            (sum - (ga + gb)[axis]).abs() < 1e-6,
                            "{sum} vs {}",
                            (ga + gb)[axis]
                        );
                        continue;
                    }
                    assert!(
                        (fd - g[axis]).abs() < 1e-6,
                        "end {end} axis {axis}: {fd} vs {}",
                        g[axis]
                    );
                }
            }
        }
    }

    #[test]
    fn smooth_visibility_matches_its_derivative() {
        for &(s, beta) in &[
            (0.0, 1.0),
            (2.0, 0.5),
            (-3.0, 2.0),
            (800.0, 1.0),
            (-800.0, 1.0),
        ] {
            let (f, df) = smooth_visibility(s, beta);
            assert!((0.0..=1.0).contains(&f) && df.is_finite());
            let h = 1e-6;
            let fd =
                (smooth_visibility(s + h, beta).0 - smooth_visibility(s - h, beta).0) / (2.0 * h);
            assert!(
                (fd - df).abs() <= 1e-7 * (1.0 + df.abs()),
                "s = {s}: {fd} vs {df}"
            );
        }
        assert_eq!(smooth_visibility(0.0, 3.0).0, 0.5);
    }
}

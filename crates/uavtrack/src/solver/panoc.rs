//! `panoc`: OpEn's PANOC on the speeds parametrisation with the exact
//! speed-tube projection as its constraint.
//!
//! PANOC (proximal averaged Newton-type method for optimal control) only
//! needs the projection onto the feasible set and `J`, `∇J`; its L-BFGS
//! steps may leave the set, so `J` is also evaluated at infeasible points.
//! `J` is smooth for any positive speeds and banks below 90°, so points
//! slightly outside the tube are evaluated as they are. Points far outside
//! (a speed below [`SPEED_FLOOR`]` · V_min` or a bank beyond
//! [`BANK_CEILING_DEG`]) get the finite value [`OUTSIDE_VALUE`] and a zero
//! gradient: PANOC's line search then rejects them and falls back to its
//! (feasible) projected-gradient half step.

use super::projection::{FeasibleSet, SpeedsSet};
use crate::objective::{NboObjective, Parametrization};
use crate::outcome::{Deadline, SolveStatus};
use optimization_engine::constraints::Constraint;
use optimization_engine::core::ExitStatus;
use optimization_engine::panoc::{PANOCCache, PANOCOptimizer};
use optimization_engine::{FunctionCallResult, SolverError};
use std::cell::{Cell, RefCell};

/// Fraction of `V_min` below which a speed counts as far outside the set.
pub const SPEED_FLOOR: f64 = 0.05;
/// Bank (degrees) beyond which a bank counts as far outside the set.
pub const BANK_CEILING_DEG: f64 = 89.0;
/// Value of `J` reported at points far outside the set.
pub const OUTSIDE_VALUE: f64 = 1e30;

impl Constraint for SpeedsSet {
    fn project(&self, x: &mut [f64]) -> FunctionCallResult {
        FeasibleSet::project(self, x);
        Ok(())
    }

    fn is_convex(&self) -> bool {
        true
    }
}

/// Domain guard of `J` in the speeds parametrisation (see the module docs).
#[derive(Debug, Clone)]
pub struct Guard {
    h: usize,
    min_speed: Vec<f64>,
    max_bank: f64,
}

impl Guard {
    /// The guard of `problem`.
    pub fn new(problem: &crate::problem::Problem) -> Self {
        Self {
            h: problem.horizon,
            min_speed: problem
                .uavs
                .iter()
                .map(|u| SPEED_FLOOR * u.limits.speed_min)
                .collect(),
            max_bank: BANK_CEILING_DEG.to_radians(),
        }
    }

    /// Whether `J` may be evaluated at `z` (speeds parametrisation).
    pub fn inside(&self, z: &[f64]) -> bool {
        z.chunks_exact(2).enumerate().all(|(i, p)| {
            let j = i / self.h;
            p[0] > self.min_speed[j] && p[1].abs() < self.max_bank && p[0].is_finite()
        })
    }
}

/// Result of one PANOC run.
pub(crate) struct PanocRun {
    pub status: SolveStatus,
    pub iterations: usize,
    pub evaluations: usize,
}

/// Runs PANOC from the scaled point `w` (feasible; `z = w / scale` in
/// physical units) and leaves its best point in `w` (the start if PANOC
/// fails); `zbuf` and `backup` are scratch of the length of `w`. The
/// deadline is OpEn's `max_duration`, checked by PANOC once per iteration
/// (an iteration is a few evaluations of `J`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn run(
    obj: &mut NboObjective,
    set: &SpeedsSet,
    guard: &Guard,
    scale: &[f64],
    cache: &mut PANOCCache,
    w: &mut [f64],
    zbuf: &mut [f64],
    backup: &mut [f64],
    tolerance: f64,
    max_iter: usize,
    deadline: Deadline,
) -> PanocRun {
    if deadline.expired() {
        return PanocRun {
            status: SolveStatus::TimeLimit,
            iterations: 0,
            evaluations: 0,
        };
    }
    let state = RefCell::new((obj, zbuf));
    let evals = Cell::new(0usize);
    let cost = |u: &[f64], c: &mut f64| -> FunctionCallResult {
        evals.set(evals.get() + 1);
        let mut st = state.borrow_mut();
        let (obj, z) = &mut *st;
        for ((z, u), d) in z.iter_mut().zip(u).zip(scale) {
            *z = u / d;
        }
        *c = if guard.inside(z) {
            obj.value(z, Parametrization::Speeds)
        } else {
            OUTSIDE_VALUE
        };
        Ok(())
    };
    let grad = |u: &[f64], g: &mut [f64]| -> FunctionCallResult {
        evals.set(evals.get() + 1);
        let mut st = state.borrow_mut();
        let (obj, z) = &mut *st;
        for ((z, u), d) in z.iter_mut().zip(u).zip(scale) {
            *z = u / d;
        }
        if guard.inside(z) {
            obj.value_and_gradient(z, Parametrization::Speeds, g);
            for (g, d) in g.iter_mut().zip(scale) {
                *g /= d;
            }
        } else {
            g.iter_mut().for_each(|v| *v = 0.0);
        }
        Ok(())
    };
    let problem = optimization_engine::Problem::new(set, grad, cost);
    let mut opt = PANOCOptimizer::new(problem, cache)
        .with_tolerance(tolerance)
        .with_max_iter(max_iter.max(1));
    if let Some(t) = deadline.remaining() {
        opt = opt.with_max_duration(t);
    }
    backup.copy_from_slice(w);
    let outcome = opt.solve(w);
    let (status, iterations) = match outcome {
        Ok(s) => (
            match s.exit_status() {
                ExitStatus::Converged => SolveStatus::Converged,
                ExitStatus::NotConvergedIterations => SolveStatus::IterationLimit,
                ExitStatus::NotConvergedOutOfTime => SolveStatus::TimeLimit,
            },
            s.iterations(),
        ),
        Err(SolverError::NotFiniteComputation(_))
        | Err(SolverError::Cost(_))
        | Err(SolverError::ProjectionFailed(_))
        | Err(SolverError::LinearAlgebraFailure(_))
        | Err(SolverError::InvalidProblemState(_)) => {
            w.copy_from_slice(backup);
            (SolveStatus::NumericalTrouble, 0)
        }
    };
    PanocRun {
        status,
        iterations,
        evaluations: evals.get(),
    }
}

//! Planner options by name: what a front end (the command line, the Python
//! bindings, the report's experiments) collects from its user, checked and
//! turned into typed [`PlannerSettings`] in one place.
//!
//! Every option but the solver's name is optional; an option left out
//! keeps the library's default of the chosen solver (its settings struct),
//! and an option the chosen solver does not have is ignored (so one set of
//! options can serve several solvers, as `montecarlo --solvers` does).
//! Every size is checked against [`crate::limits`] before anything is
//! built. Errors name the option through the caller's spelling
//! ([`PlannerOptions::settings_with`]: `--node-budget` on the command line,
//! `node_budget` in Python).

use super::PlannerSettings;
use crate::error::InputError;
use crate::limits::{
    MAX_HYBRID_LEAVES, MAX_K, MAX_NODE_BUDGET, MAX_STARTS, MAX_TIME_LIMIT_S, check_size,
};
use crate::search::exact::ExactMethod;
use crate::solver::Algorithm;
use std::time::Duration;

/// Options of a planner chosen by name (see the module docs).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlannerOptions {
    /// Local algorithm (`pqn`, `panoc`, `box`) of `local`, `multistart`,
    /// `hybrid` and `global`.
    pub algorithm: Option<String>,
    /// Starts of `multistart` (and of `global`'s root multi-start).
    pub starts: Option<u64>,
    /// Master seed of the random starts.
    pub seed: Option<u64>,
    /// `K`, nodes kept per depth (`prune-a`, `prune-b`, `beam`).
    pub k: Option<u64>,
    /// Weight `w` of PrunMethod-B, in `[0, 1]`.
    pub weight: Option<f64>,
    /// Node budget of the tree solvers (open boxes of `global`).
    pub node_budget: Option<u64>,
    /// Exact method of `tree`: `bnb`, `best-first`, `enumerate`.
    pub tree_method: Option<String>,
    /// Discrete leaves refined by `hybrid`.
    pub hybrid_leaves: Option<u64>,
    /// Best starts of every `multistart` call polished on a finer smoothing
    /// stage and the exact visibility (`0` to [`MAX_STARTS`]): sets both
    /// [`crate::solver::MultistartSettings::polished_starts`] (one-shot
    /// plans; default 2) and
    /// [`crate::solver::MultistartSettings::warm_polished_starts`] (calls
    /// given a warm plan and receding-horizon steps; default 0).
    pub polished_starts: Option<u64>,
    /// Relative gap target of `global`, in `[0, 1)`.
    pub gap: Option<f64>,
    /// Wall-clock limit of one planning call (s): finite, > 0, at most
    /// [`MAX_TIME_LIMIT_S`].
    pub time_limit: Option<f64>,
}

impl PlannerOptions {
    /// The checked time limit (errors name it `time_limit`).
    pub fn time_limit(&self) -> Result<Option<Duration>, InputError> {
        self.checked_time_limit_with(&|k| k.to_string())
    }

    /// [`PlannerOptions::time_limit`], naming the option `key("time_limit")`.
    pub fn checked_time_limit_with(
        &self,
        key: &dyn Fn(&str) -> String,
    ) -> Result<Option<Duration>, InputError> {
        match self.time_limit {
            None => Ok(None),
            Some(t) if t.is_finite() && t > 0.0 && t <= MAX_TIME_LIMIT_S => {
                Ok(Some(Duration::from_secs_f64(t)))
            }
            Some(t) => Err(InputError::new(
                key("time_limit"),
                format!("must be finite, > 0 and at most {MAX_TIME_LIMIT_S:e} s, got {t}"),
            )),
        }
    }

    /// The typed, validated settings of the solver `solver` with these
    /// options; errors name the options as the library spells them
    /// (`node_budget`, `hybrid_leaves`, …).
    pub fn settings(&self, solver: &str) -> Result<PlannerSettings, InputError> {
        self.settings_with(solver, &|k| k.to_string())
    }

    /// [`PlannerOptions::settings`], naming an option in errors by
    /// `key(name)` (`name` is the field's name, e.g. `node_budget`).
    pub fn settings_with(
        &self,
        solver: &str,
        key: &dyn Fn(&str) -> String,
    ) -> Result<PlannerSettings, InputError> {
        // Sizes first, before anything is built.
        let sizes = [
            ("starts", self.starts, MAX_STARTS as u64),
            ("k", self.k, MAX_K as u64),
            ("node_budget", self.node_budget, MAX_NODE_BUDGET),
            (
                "hybrid_leaves",
                self.hybrid_leaves,
                MAX_HYBRID_LEAVES as u64,
            ),
        ];
        for (name, value, max) in sizes {
            if let Some(v) = value {
                check_size(&key(name), v, max)?;
            }
        }
        if let Some(n) = self.polished_starts
            && n > MAX_STARTS as u64
        {
            return Err(InputError::new(
                key("polished_starts"),
                format!("must be at most {MAX_STARTS}, got {n}"),
            ));
        }
        if let Some(w) = self.weight
            && !(0.0..=1.0).contains(&w)
        {
            return Err(InputError::new(
                key("weight"),
                format!("must be in [0, 1], got {w}"),
            ));
        }
        if let Some(g) = self.gap
            && !(g.is_finite() && (0.0..1.0).contains(&g))
        {
            return Err(InputError::new(
                key("gap"),
                format!("must be in [0, 1), got {g}"),
            ));
        }
        let time_limit = self.checked_time_limit_with(key)?;
        let algorithm = match &self.algorithm {
            Some(a) => Some(
                a.parse::<Algorithm>()
                    .map_err(|e| InputError::new(key("algorithm"), e.message))?,
            ),
            None => None,
        };
        let method = match &self.tree_method {
            Some(m) => Some(ExactMethod::from_name(m).ok_or_else(|| {
                InputError::new(
                    key("tree_method"),
                    format!("unknown tree method '{m}'; available: bnb, best-first, enumerate"),
                )
            })?),
            None => None,
        };
        // The registry's message names the key `solver` and the choices.
        let mut s = PlannerSettings::default_for(solver.trim())?.with_time_limit(time_limit);
        if let Some(a) = algorithm {
            s = s.with_algorithm(a);
        }
        if let Some(seed) = self.seed {
            s = s.with_seed(seed);
        }
        if let Some(n) = self.starts {
            s = s.with_starts(n as usize);
        }
        if let Some(k) = self.k {
            s = s.with_k(k as usize);
        }
        if let Some(w) = self.weight {
            s = s.with_weight(w);
        }
        if let Some(b) = self.node_budget {
            s = s.with_node_budget(b);
        }
        if let Some(g) = self.gap {
            s = s.with_gap(g);
        }
        match &mut s {
            PlannerSettings::Tree(t) => {
                if let Some(m) = method {
                    t.method = m;
                }
            }
            PlannerSettings::Hybrid(h) => {
                if let Some(l) = self.hybrid_leaves {
                    h.leaves = l as usize;
                }
            }
            PlannerSettings::Multistart(m) => {
                if let Some(n) = self.polished_starts {
                    m.polished_starts = n as usize;
                    m.warm_polished_starts = n as usize;
                }
            }
            _ => {}
        }
        s.validate()?;
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_left_out_keep_the_solvers_defaults() {
        let none = PlannerOptions::default();
        for name in super::super::SOLVERS {
            assert_eq!(
                none.settings(name).unwrap(),
                PlannerSettings::default_for(name).unwrap(),
                "{name}"
            );
        }
    }

    #[test]
    fn options_reach_the_solver_and_errors_name_them() {
        let o = PlannerOptions {
            starts: Some(3),
            seed: Some(7),
            tree_method: Some("enumerate".into()),
            hybrid_leaves: Some(2),
            polished_starts: Some(3),
            ..Default::default()
        };
        match o.settings("multistart").unwrap() {
            PlannerSettings::Multistart(m) => {
                assert_eq!(
                    (m.starts, m.seed, m.polished_starts, m.warm_polished_starts),
                    (3, 7, 3, 3)
                );
            }
            other => panic!("{other:?}"),
        }
        match o.settings("tree").unwrap() {
            PlannerSettings::Tree(t) => assert_eq!(t.method, ExactMethod::Enumerate),
            other => panic!("{other:?}"),
        }
        match o.settings("hybrid").unwrap() {
            PlannerSettings::Hybrid(h) => assert_eq!(h.leaves, 2),
            other => panic!("{other:?}"),
        }
        let flag = |k: &str| format!("--{}", k.replace('_', "-"));
        let bad = PlannerOptions {
            node_budget: Some(u64::MAX),
            ..Default::default()
        };
        assert_eq!(
            bad.settings_with("tree", &flag).unwrap_err().key,
            "--node-budget"
        );
        let bad = PlannerOptions {
            polished_starts: Some(MAX_STARTS as u64 + 1),
            ..Default::default()
        };
        assert_eq!(
            bad.settings_with("multistart", &flag).unwrap_err().key,
            "--polished-starts"
        );
        let bad = PlannerOptions {
            time_limit: Some(f64::NAN),
            ..Default::default()
        };
        assert_eq!(bad.settings("local").unwrap_err().key, "time_limit");
        let bad = PlannerOptions {
            algorithm: Some("nope".into()),
            ..Default::default()
        };
        assert_eq!(
            bad.settings_with("local", &flag).unwrap_err().key,
            "--algorithm"
        );
        assert_eq!(
            PlannerOptions::default().settings("nope").unwrap_err().key,
            "solver"
        );
    }
}

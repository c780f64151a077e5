//! Multi-start: local solves from many starting plans, in parallel.
//!
//! Start 0 is the given plan (or the all-zero plan); starts `1..N` are
//! uniform random plans in the control box, drawn in order from a
//! `ChaCha8` generator seeded with [`MultistartSettings::seed`]
//! ([`StartStream`]). The starts are drawn lazily, [`BATCH`] at a time, and
//! each batch is solved in parallel on the current rayon pool (or on a pool
//! of [`MultistartSettings::threads`] threads), each worker with its own
//! [`LocalSolver`] workspace; only the best start and the first
//! [`MAX_START_RECORDS`] per-start records are kept, so memory does not
//! grow with `N`. The best is the smallest objective (ties: the lowest
//! index); with no-fly discs or a separation, the best *feasible* plan
//! ([`LocalResult::better_than`]: feasible first, then the objective; when
//! no start ends feasible, the least-violating one). Each local solve depends only on its start, so the output is
//! bit-identical whatever the number of threads, as long as no time limit
//! is set.
//!
//! **Shared polish.** With occluders or footprints every start ends on the
//! finest smoothing stage of the smoothed coverage (unless
//! [`LocalSettings::polish`]); a finer smoothing stage and the
//! exact-visibility stages then run only on the
//! [`MultistartSettings::polished_starts`] best starts of a one-shot plan
//! (no first start given; [`MultistartSettings::warm_polished_starts`]
//! with one, and at every receding-horizon step, [`Planner::plan_step`]),
//! once every start is solved ([`LocalSolver::polish`], from
//! the start's plan and its multipliers, with the plan moved off a
//! visibility edge if it ends on one); each of them keeps the better of
//! its plans before and after, and the best is chosen again among them.
//!
//! With a time limit ([`MultistartSettings::time_limit`]) the deadline is
//! checked before every start (start 0 always runs) and inside every
//! start's local solve; the best of the starts solved so far is returned
//! with status [`SolveStatus::TimeLimit`].

use super::local::{
    LocalResult, LocalSettings, LocalSolver, Staged, local_solver, local_stats, warm_start,
};
use crate::error::{InputError, Result as LibResult};
use crate::limits::{MAX_START_RECORDS, MAX_STARTS, MAX_THREADS, check_size};
use crate::objective::constraints::Penalty;
use crate::outcome::{
    Deadline, MultistartStats, PlanOutcome, Planner, ProblemShape, SolveStatus, SolverStats,
    StartRecord, check_time_limit,
};
use crate::plan::Plan;
use crate::problem::Problem;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// Starts drawn and solved per parallel batch (bounds the memory of the
/// starts in flight; results do not depend on it).
pub const BATCH: usize = 256;

/// Settings of the multi-start solver.
#[derive(Debug, Clone, PartialEq)]
pub struct MultistartSettings {
    /// Settings of every local solve. Default [`LocalSettings::default`].
    pub local: LocalSettings,
    /// Number of starts `N` (1 to [`MAX_STARTS`]). Default `10`.
    pub starts: usize,
    /// Seed of the random starts. Default `1`.
    pub seed: u64,
    /// Worker threads (at most [`MAX_THREADS`]); `0` (the default) runs on
    /// the current rayon pool.
    pub threads: usize,
    /// Wall-clock limit of the whole multi-start call; default none.
    pub time_limit: Option<Duration>,
    /// With occluders or footprints and without [`LocalSettings::polish`],
    /// in a one-shot plan (no first start given): how many of the best
    /// starts (by [`LocalResult::better_than`], after every start has
    /// ended on the finest smoothing stage) are polished
    /// ([`LocalSolver::polish`]: one smoothing stage finer, then the exact
    /// visibility, from the start's plan and multipliers); each keeps the
    /// better of its plan before and after. `0` polishes none; at most
    /// [`MAX_STARTS`]. Calls given a first start (a warm plan: a
    /// receding-horizon step) polish [`Self::warm_polished_starts`]
    /// instead. Default `2`: on the nine constrained scenarios of the
    /// IPOPT side by side (bench/peers, `--starts 10`) it reaches an exact
    /// `J` at least as good as IPOPT's best of the same 10 starts on every
    /// one, where polishing none was up to 0.6 % worse; `1` stayed 0.01 %
    /// worse than IPOPT on `plaza`; `3` and `10` found no better plan
    /// (but for at most 6e-7 relative, on `wind` and `urban`) at more
    /// time (bench/notes/ipopt25.md).
    pub polished_starts: usize,
    /// [`Self::polished_starts`] of the calls given a first start (a warm
    /// plan: in a receding horizon, the previous plan shifted) and of
    /// every receding-horizon step ([`Planner::plan_step`], the closed
    /// loop's first step included, which has no warm plan). Default
    /// `0`: in the receding-horizon loop on `urban` polishing 2 starts
    /// made the aware planning 15.5× the blind one's instead of 5.1×,
    /// with a worse mean error in the run measured (4.09 m against
    /// 3.22 m; BENCHMARKS.md, "Shared polish"). At most [`MAX_STARTS`].
    pub warm_polished_starts: usize,
    /// With an environment (occluders, no-fly discs or a separation) and
    /// a given first start (a warm plan: in a receding horizon, the
    /// previous plan shifted): how many of the random starts (starts
    /// `1..N`) run their staged solve to its end. Every random start first
    /// runs [`SCREEN_STAGES`] stage(s) of it ([`LocalSolver::screen`]); the
    /// `refined_starts` with the lowest working objective there (ties: the
    /// lower index) are resumed ([`LocalSolver::resume`]), the others end
    /// there with their best plan so far (status
    /// [`SolveStatus::IterationLimit`]). Start 0 always runs to its end.
    /// `0`, or at least `N − 1`, refines every start (no screening);
    /// without a first start (a one-shot plan) or without an environment
    /// every start is refined. Default `4` (with the full screening
    /// stage, [`Self::screen_iter`] `None`): in the receding-horizon loop
    /// on `urban` (one thread, 100 steps, 100 runs of `reproduce`'s
    /// environment study) a mean error of 2.767 m against 2.793 m with `5`
    /// and 15 % fewer evaluations per step (runs 0–99 of the `urban_loop`
    /// example: 2.744 m against 2.760 m, paired difference −0.016 ±
    /// 0.018 m, 803 against 945 evaluations); the aware/blind planning-time
    /// ratio on run 0 2.72× against 3.39× (BENCHMARKS.md, "Screening of the
    /// random starts"). Earlier, over runs 0–3: `5` cut the evaluations
    /// per step from 1811 (no screening) to 844 at 2.33 m against 2.36 m;
    /// `3` to 629 but at 2.39 m. Over runs 0–15: `5` 2.55 m and 872
    /// evaluations, `4` 2.54 m and 741, `3` 2.63 m and 632
    /// (bench/notes/ratio25.md); over runs 0–99 `3` 2.785 m.
    pub refined_starts: usize,
    /// With the screening of [`Self::refined_starts`]: the iteration limit
    /// of each steering stage among the [`SCREEN_STAGES`] stage(s) every
    /// random start runs before it (the stages before the last kind,
    /// [`LocalSolver::screen`]; the resumed starts run their later stages
    /// with [`LocalSettings::stage_iter`]); `None` uses
    /// [`LocalSettings::stage_iter`] (the screened stage is then the same
    /// as the staged solve's). At least `1`. Default `None`: a cap of 10
    /// iterations (with `refined_starts = 4`) cut the aware evaluations
    /// per step on `urban` by another 10 % (723 against 803 over runs
    /// 0–99 of the `urban_loop` example; aware/blind time ratio 2.39× on
    /// run 0) but at a worse mean error: 2.809 m against 2.744 m there,
    /// 2.871 m against 2.767 m over the 100 runs of `reproduce`'s
    /// environment study; caps of 15 (2.833 m) and 5 refined starts with
    /// a cap of 10 (2.836 m) were worse too (BENCHMARKS.md, "Screening of
    /// the random starts"; bench/notes/ratio25.md for runs 0–63).
    pub screen_iter: Option<usize>,
}

/// Stages of the staged solve every random start runs before the
/// screening of [`MultistartSettings::refined_starts`].
pub const SCREEN_STAGES: usize = 1;

impl Default for MultistartSettings {
    fn default() -> Self {
        Self {
            local: LocalSettings::default(),
            starts: 10,
            seed: 1,
            threads: 0,
            time_limit: None,
            polished_starts: 2,
            warm_polished_starts: 0,
            refined_starts: 4,
            screen_iter: None,
        }
    }
}

impl MultistartSettings {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), InputError> {
        self.local.validate()?;
        check_size("starts", self.starts as u64, MAX_STARTS as u64)?;
        for (key, n) in [
            ("polished_starts", self.polished_starts),
            ("warm_polished_starts", self.warm_polished_starts),
        ] {
            if n > MAX_STARTS {
                return Err(InputError::new(
                    key,
                    format!("must be at most {MAX_STARTS}, got {n}"),
                ));
            }
        }
        if self.screen_iter == Some(0) {
            return Err(InputError::new("screen_iter", "must be >= 1, got 0"));
        }
        if self.threads > MAX_THREADS {
            return Err(InputError::new(
                "threads",
                format!("must be at most {MAX_THREADS}, got {}", self.threads),
            ));
        }
        check_time_limit("time_limit", self.time_limit)
    }
}

/// One start and its local solve.
#[derive(Debug, Clone, PartialEq)]
pub struct StartResult {
    /// Start index.
    pub index: usize,
    /// The starting controls (flat layout of [`crate::Plan::to_flat`]).
    pub initial: Vec<f64>,
    /// The local solve from it.
    pub result: LocalResult,
}

/// Result of a multi-start solve.
#[derive(Debug, Clone, PartialEq)]
pub struct MultistartResult {
    /// Index of the best start.
    pub best: usize,
    /// The best start.
    pub best_start: StartResult,
    /// The first [`MAX_START_RECORDS`] starts solved, in start order.
    pub starts: Vec<StartResult>,
    /// Starts solved (all of them unless the time limit tripped).
    pub starts_run: usize,
    /// Whether the time limit stopped the solve.
    pub timed_out: bool,
    /// Total iterations over all starts.
    pub total_iterations: u64,
    /// Total evaluations of `J` over all starts.
    pub total_evaluations: u64,
    /// Wall-clock time of the whole solve.
    pub time: Duration,
    /// The penalty (multipliers, `ρ`) at the end of start 0's solve, for a
    /// warm start of the next receding-horizon step; `None` without
    /// constraints.
    pub first_penalty: Option<Penalty>,
}

impl MultistartResult {
    /// The best start's local result.
    pub fn best_result(&self) -> &LocalResult {
        &self.best_start.result
    }

    /// Total iterations over all starts.
    pub fn iterations(&self) -> usize {
        usize::try_from(self.total_iterations).unwrap_or(usize::MAX)
    }

    /// Total evaluations of `J` over all starts.
    pub fn evaluations(&self) -> usize {
        usize::try_from(self.total_evaluations).unwrap_or(usize::MAX)
    }

    /// Status of the solve: [`SolveStatus::TimeLimit`] if the time limit
    /// tripped, else the best start's.
    pub fn status(&self) -> SolveStatus {
        if self.timed_out {
            SolveStatus::TimeLimit
        } else {
            self.best_result().status
        }
    }
}

/// The starting points in order: `first` (or zeros), then uniform random
/// controls in the box drawn from `ChaCha8Rng::seed_from_u64(seed)`.
#[derive(Debug, Clone)]
pub struct StartStream {
    lo: Vec<f64>,
    hi: Vec<f64>,
    first: Option<Vec<f64>>,
    rng: ChaCha8Rng,
}

impl StartStream {
    /// The stream of `problem`.
    ///
    /// # Panics
    /// If `first` has the wrong length.
    pub fn new(problem: &Problem, seed: u64, first: Option<&[f64]>) -> Self {
        let (lo, hi) = problem.control_bounds();
        let first = Some(match first {
            Some(x) => {
                assert_eq!(x.len(), lo.len(), "first start has the wrong length");
                x.to_vec()
            }
            None => vec![0.0; lo.len()],
        });
        Self {
            lo,
            hi,
            first,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }
}

impl Iterator for StartStream {
    type Item = Vec<f64>;

    fn next(&mut self) -> Option<Vec<f64>> {
        if let Some(f) = self.first.take() {
            return Some(f);
        }
        let rng = &mut self.rng;
        Some(
            self.lo
                .iter()
                .zip(&self.hi)
                .map(|(l, h)| rng.random_range(*l..=*h))
                .collect(),
        )
    }
}

/// The `settings.starts` starting points of [`StartStream`], all at once
/// (for tests and benchmarks; the solver draws them lazily).
///
/// # Panics
/// If `first` has the wrong length.
pub fn start_points(
    problem: &Problem,
    settings: &MultistartSettings,
    first: Option<&[f64]>,
) -> Vec<Vec<f64>> {
    StartStream::new(problem, settings.seed, first)
        .take(settings.starts)
        .collect()
}

/// Runs the multi-start solver (see the module docs) on its own
/// workspaces. `settings` should be valid ([`MultistartSettings::validate`]).
///
/// # Panics
/// If `settings` are invalid or `first` has the wrong length.
pub fn multistart(
    problem: &Problem,
    settings: &MultistartSettings,
    first: Option<&[f64]>,
) -> MultistartResult {
    if let Err(e) = settings.validate() {
        panic!("invalid multi-start settings: {e}");
    }
    let deadline = Deadline::after(settings.time_limit);
    let mut solvers = Vec::new();
    let pool = make_pool(settings.threads);
    install(pool.as_ref(), || {
        run(
            problem,
            settings,
            first,
            None,
            &mut solvers,
            deadline,
            false,
        )
    })
}

fn make_pool(threads: usize) -> Option<rayon::ThreadPool> {
    if threads == 0 {
        return None;
    }
    // No pool could be made: the current one gives the same results.
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .ok()
}

fn install<R: Send>(pool: Option<&rayon::ThreadPool>, f: impl FnOnce() -> R + Send) -> R {
    match pool {
        Some(p) => p.install(f),
        None => f(),
    }
}

/// The solve proper on the current pool, with `solvers` as the workers'
/// workspaces (grown to the pool's size and pointed at `problem`).
/// Start 0 is warm-started from `warm_penalty` ([`LocalSolver::solve_warm`]).
fn run(
    problem: &Problem,
    settings: &MultistartSettings,
    first: Option<&[f64]>,
    warm_penalty: Option<&Penalty>,
    solvers: &mut Vec<LocalSolver>,
    deadline: Deadline,
    receding: bool,
) -> MultistartResult {
    let t0 = Instant::now();
    let workers = rayon::current_num_threads().clamp(1, settings.starts.max(1));
    for s in solvers.iter_mut() {
        s.reset(problem);
    }
    while solvers.len() < workers {
        solvers.push(LocalSolver::new(problem, settings.local.clone()));
    }
    let mut stream = StartStream::new(problem, settings.seed, first);
    let mut acc = Collected::default();
    let mut timed_out = false;
    let mut next = 0usize;
    let mut first_penalty = None;
    // The polish of the best starts (module docs): one-shot plans and
    // warm ones each have their number.
    let polished = if receding || first.is_some() {
        settings.warm_polished_starts
    } else {
        settings.polished_starts
    };
    let polish = polished > 0
        && !settings.local.polish
        && solvers.first().is_some_and(LocalSolver::has_coverage_edges);
    acc.polish = if polish { polished } else { 0 };
    // The screening of the random starts (module docs).
    let refined = settings.refined_starts;
    let screen = first.is_some()
        && refined > 0
        && refined + 1 < settings.starts
        && solvers.first().is_some_and(LocalSolver::is_staged);
    let screen_iter = settings.screen_iter.unwrap_or(settings.local.stage_iter);
    // The screened starts to refine, best first: (index, start, state).
    let mut kept: Vec<(usize, Vec<f64>, Staged)> = Vec::new();
    while next < settings.starts {
        if next > 0 && deadline.expired() {
            timed_out = true;
            break;
        }
        let n = BATCH.min(settings.starts - next);
        let batch: Vec<Vec<f64>> = stream.by_ref().take(n).collect();
        let chunk = n.div_ceil(workers);
        let base = next;
        let results: Vec<Vec<Solved>> = solvers[..workers]
            .par_iter_mut()
            .zip(batch.par_chunks(chunk))
            .enumerate()
            .map(|(c, (solver, starts))| {
                starts
                    .iter()
                    .enumerate()
                    .map(|(k, x0)| {
                        let index = base + c * chunk + k;
                        if index == 0 {
                            let r = solver.solve_warm(x0, deadline, warm_penalty);
                            Solved::Done(Some(r), solver.last_penalty().cloned())
                        } else if deadline.expired() {
                            Solved::Done(None, None)
                        } else if screen {
                            let st = solver.screen(x0, deadline, SCREEN_STAGES, screen_iter);
                            if st.done() {
                                let (r, pen) = st.into_result();
                                Solved::Done(Some(r), pen.filter(|_| polish))
                            } else {
                                Solved::Paused(st)
                            }
                        } else {
                            let r = solver.solve_until(x0, deadline);
                            let pen = if polish {
                                solver.last_penalty().cloned()
                            } else {
                                None
                            };
                            Solved::Done(Some(r), pen)
                        }
                    })
                    .collect()
            })
            .collect();
        for (k, (initial, solved)) in batch
            .into_iter()
            .zip(results.into_iter().flatten())
            .enumerate()
        {
            let index = base + k;
            match solved {
                Solved::Done(r, pen) => {
                    if index == 0 {
                        first_penalty.clone_from(&pen);
                    }
                    let Some(result) = r else {
                        timed_out = true;
                        continue;
                    };
                    acc.add(
                        StartResult {
                            index,
                            initial,
                            result,
                        },
                        pen,
                    );
                }
                Solved::Paused(st) => {
                    // Kept in order of the working objective (ties: the
                    // lower index); the one pushed out ends where it is.
                    let v = st.value();
                    let at = kept
                        .iter()
                        .position(|(_, _, o)| v < o.value() || o.value().is_nan() && !v.is_nan())
                        .unwrap_or(kept.len());
                    kept.insert(at, (index, initial, st));
                    if kept.len() > refined {
                        let (index, initial, st) = kept.pop().expect("longer than refined");
                        let (result, pen) = st.into_result();
                        acc.add(
                            StartResult {
                                index,
                                initial,
                                result,
                            },
                            pen.filter(|_| polish),
                        );
                    }
                }
            }
        }
        next += n;
    }
    if !kept.is_empty() {
        // The screened starts kept are resumed, shared out over the
        // workers (a time limit that has passed ends them where they are).
        let chunk = kept.len().div_ceil(workers);
        let mut parts: Vec<Vec<(usize, Vec<f64>, Staged)>> = Vec::new();
        let mut it = kept.into_iter();
        loop {
            let part: Vec<_> = it.by_ref().take(chunk).collect();
            if part.is_empty() {
                break;
            }
            parts.push(part);
        }
        let expired = deadline.expired();
        timed_out |= expired;
        let done: Vec<Vec<(StartResult, Option<Penalty>)>> = solvers[..workers]
            .par_iter_mut()
            .zip(parts.into_par_iter())
            .map(|(solver, part)| {
                part.into_iter()
                    .map(|(index, initial, st)| {
                        let (result, pen) = if expired {
                            st.into_result()
                        } else {
                            let r = solver.resume(st, deadline);
                            (r, solver.last_penalty().cloned())
                        };
                        let start = StartResult {
                            index,
                            initial,
                            result,
                        };
                        (start, pen.filter(|_| polish))
                    })
                    .collect()
            })
            .collect();
        for (start, pen) in done.into_iter().flatten() {
            if start.result.status == SolveStatus::TimeLimit {
                timed_out = true;
            }
            acc.add(start, pen);
        }
    }
    timed_out |= acc.timed_out;
    let Collected {
        mut best,
        mut records,
        candidates,
        mut iterations,
        mut evaluations,
        solved: run_count,
        ..
    } = acc;
    if polish && !candidates.is_empty() && !deadline.expired() {
        // The exact-visibility polish of the best starts, shared out over
        // the workers; each start keeps the better of its two plans.
        let chunk = candidates.len().div_ceil(workers);
        let polished: Vec<Vec<LocalResult>> = solvers[..workers]
            .par_iter_mut()
            .zip(candidates.par_chunks(chunk))
            .map(|(solver, cands)| {
                cands
                    .iter()
                    .map(|(c, pen)| solver.polish(&c.result.x, deadline, pen.as_ref()))
                    .collect()
            })
            .collect();
        for ((mut start, _), p) in candidates.into_iter().zip(polished.into_iter().flatten()) {
            iterations += p.iterations as u64;
            evaluations += p.evaluations as u64;
            if p.status == SolveStatus::TimeLimit {
                timed_out = true;
            }
            let r = &mut start.result;
            let (it, ev, st, time) = (
                r.iterations + p.iterations,
                r.evaluations + p.evaluations,
                r.stages + p.stages,
                r.time + p.time,
            );
            if p.better_than(r) {
                *r = p;
            }
            r.iterations = it;
            r.evaluations = ev;
            r.stages = st;
            r.time = time;
            if let Some(rec) = records.iter_mut().find(|x| x.index == start.index) {
                *rec = start.clone();
            }
            // The best before the polish was the first candidate: the
            // best after it is the best of the polished ones.
            let better = match &best {
                Some(b) if b.index != start.index => ranks_before(&start, b),
                _ => true,
            };
            if better {
                best = Some(start);
            }
        }
    }
    let best_start = best.expect("start 0 always runs");
    MultistartResult {
        best: best_start.index,
        best_start,
        starts: records,
        starts_run: run_count,
        timed_out,
        total_iterations: iterations,
        total_evaluations: evaluations,
        time: t0.elapsed(),
        first_penalty,
    }
}

/// How a start's solve in a batch ended.
enum Solved {
    /// Solved (`None`: not run, the time limit had passed), with its
    /// penalty when it is needed (start 0's, or for the polish).
    Done(Option<LocalResult>, Option<Penalty>),
    /// Screened: paused after [`SCREEN_STAGES`] stages.
    Paused(Staged),
}

/// Whether start `a` ranks before start `b`: better
/// ([`LocalResult::better_than`]), or as good with the lower index.
fn ranks_before(a: &StartResult, b: &StartResult) -> bool {
    a.result.better_than(&b.result) || !b.result.better_than(&a.result) && a.index < b.index
}

/// The starts solved so far: the best, the records, the polish candidates
/// and the totals (starts may end out of order: the screened ones last).
#[derive(Default)]
struct Collected {
    best: Option<StartResult>,
    records: Vec<StartResult>,
    /// The best `polish` starts so far, best first (none when `polish`
    /// is 0).
    candidates: Vec<(StartResult, Option<Penalty>)>,
    polish: usize,
    iterations: u64,
    evaluations: u64,
    solved: usize,
    timed_out: bool,
}

impl Collected {
    fn add(&mut self, start: StartResult, pen: Option<Penalty>) {
        self.solved += 1;
        self.iterations += start.result.iterations as u64;
        self.evaluations += start.result.evaluations as u64;
        if start.result.status == SolveStatus::TimeLimit {
            self.timed_out = true;
        }
        // The first `MAX_START_RECORDS` starts solved, in start order.
        let at = self
            .records
            .iter()
            .position(|r| r.index > start.index)
            .unwrap_or(self.records.len());
        if at < MAX_START_RECORDS {
            self.records.insert(at, start.clone());
            self.records.truncate(MAX_START_RECORDS);
        }
        if self.polish > 0 {
            let at = self
                .candidates
                .iter()
                .position(|(c, _)| ranks_before(&start, c))
                .unwrap_or(self.candidates.len());
            if at < self.polish {
                self.candidates.insert(at, (start.clone(), pen));
                self.candidates.truncate(self.polish);
            }
        }
        let better = match &self.best {
            None => true,
            Some(b) => ranks_before(&start, b),
        };
        if better {
            self.best = Some(start);
        }
    }
}

/// `multistart`: local solves from the warm plan and seeded random starts;
/// the best is returned. The planner keeps one [`LocalSolver`] per worker
/// (and its thread pool, if [`MultistartSettings::threads`] is set) across
/// calls. Given a warm plan (in a receding horizon, the previous plan
/// shifted), its last controls are screened for feasibility
/// ([`super::local::screen_last_controls`]) and start 0 is warm-started
/// from start 0's multipliers of the previous call
/// ([`LocalSolver::solve_warm`]); the random starts run the cold
/// continuation, so the result depends on the previous call only through
/// the warm plan and start 0's multipliers (a fresh planner per run keeps
/// runs independent of each other and of the thread count).
#[derive(Debug)]
pub struct MultistartPlanner {
    settings: MultistartSettings,
    workspace: Option<(ProblemShape, Vec<LocalSolver>)>,
    pool: Option<rayon::ThreadPool>,
    /// Start 0's penalty at the end of the last call: the warm start of
    /// the multipliers when the next call is given a warm plan.
    warm_penalty: Option<Penalty>,
}

impl MultistartPlanner {
    /// A planner with `settings` (checked at the first [`Planner::plan`]).
    pub fn new(settings: MultistartSettings) -> Self {
        Self {
            pool: make_pool(settings.threads),
            settings,
            workspace: None,
            warm_penalty: None,
        }
    }

    /// The settings.
    pub fn settings(&self) -> &MultistartSettings {
        &self.settings
    }
}

impl Default for MultistartPlanner {
    fn default() -> Self {
        Self::new(MultistartSettings::default())
    }
}

impl Planner for MultistartPlanner {
    fn name(&self) -> String {
        "multistart".into()
    }

    fn plan(&mut self, problem: &Problem, warm: Option<&Plan>) -> LibResult<PlanOutcome> {
        self.solve(problem, warm, false)
    }

    /// A receding-horizon step polishes
    /// [`MultistartSettings::warm_polished_starts`] starts, with or without
    /// a warm plan (the first step of a closed loop has none).
    fn plan_step(&mut self, problem: &Problem, warm: Option<&Plan>) -> LibResult<PlanOutcome> {
        self.solve(problem, warm, true)
    }

    fn fresh(&self) -> Box<dyn Planner> {
        Box::new(Self::new(self.settings.clone()))
    }
}

impl MultistartPlanner {
    /// [`Planner::plan`] (`step` false) and [`Planner::plan_step`] (`step`
    /// true).
    fn solve(
        &mut self,
        problem: &Problem,
        warm: Option<&Plan>,
        step: bool,
    ) -> LibResult<PlanOutcome> {
        let s = &self.settings;
        s.validate()?;
        let deadline = Deadline::after(s.time_limit);
        let first = warm_start(problem, warm)?;
        let shape = ProblemShape::of(problem);
        let solvers = match &mut self.workspace {
            Some((sh, solvers)) if *sh == shape => solvers,
            _ => {
                // Checks the local settings against this problem once.
                let mut slot = None;
                local_solver(&mut slot, problem, &s.local)?;
                let solver = slot.map(|(_, l)| l).into_iter().collect();
                &mut self.workspace.insert((shape, solver)).1
            }
        };
        // The multipliers of the previous call warm-start start 0 only
        // with a warm plan (the previous plan shifted, in a receding
        // horizon).
        let warm_penalty = self.warm_penalty.take().filter(|_| first.is_some());
        let res = install(self.pool.as_ref(), || {
            run(
                problem,
                s,
                first.as_deref(),
                warm_penalty.as_ref(),
                solvers,
                deadline,
                step,
            )
        });
        self.warm_penalty = res.first_penalty.clone();
        let n_uav = problem.uavs.len();
        let best = res.best_result();
        let stats = MultistartStats {
            local: local_stats(&s.local, best),
            seed: s.seed,
            starts_requested: s.starts,
            starts_run: res.starts_run,
            best_start: res.best,
            iterations: res.total_iterations,
            evaluations: res.total_evaluations,
            records: res
                .starts
                .iter()
                .map(|st| StartRecord {
                    index: st.index,
                    initial: Plan::from_flat(&st.initial, n_uav),
                    objective: st.result.objective,
                    status: st.result.status,
                    iterations: st.result.iterations,
                    evaluations: st.result.evaluations,
                    stationarity: st.result.stationarity,
                    time: st.result.time,
                    violation: st.result.violation,
                })
                .collect(),
        };
        Ok(PlanOutcome {
            solver: self.name(),
            plan: Plan::from_flat(&best.x, n_uav),
            objective: best.objective,
            status: res.status(),
            precompute_time: Duration::ZERO,
            solve_time: res.time,
            stats: SolverStats::Multistart(stats),
        })
    }
}

//! The one clock of every solver: a wall-clock [`Deadline`], and the
//! cancel flag that stops a solve through the same checks.
//!
//! A caller that wants to stop a running solve (the Python bindings on
//! Ctrl-C) raises a shared [`AtomicBool`]; every thread that runs the solve
//! carries it with [`set_cancel_flag`] (a rayon pool's `start_handler`
//! sets it on each worker), and [`Deadline::expired`] reports `true` on
//! those threads once it is raised. The solver then returns as it does at a
//! time limit; the caller discards that result.

use std::cell::RefCell;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

thread_local! {
    static CANCEL: RefCell<Option<Arc<AtomicBool>>> = const { RefCell::new(None) };
}

/// Sets (or with `None` clears) the cancel flag of the current thread:
/// while it is raised, every [`Deadline`] checked on this thread, even
/// [`Deadline::NONE`], has expired. Returns the previous flag.
pub fn set_cancel_flag(flag: Option<Arc<AtomicBool>>) -> Option<Arc<AtomicBool>> {
    CANCEL.with(|c| c.replace(flag))
}

/// Whether the current thread's cancel flag is raised.
#[inline]
pub fn cancelled() -> bool {
    CANCEL.with(|c| {
        c.borrow()
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    })
}

/// A point in (monotonic) wall-clock time after which a solver stops and
/// returns its best plan so far with status
/// [`super::SolveStatus::TimeLimit`]; or no deadline at all.
///
/// It also expires when the current thread's cancel flag is raised
/// ([`set_cancel_flag`]).
///
/// Every solver checks it inside its inner loops (each local iteration and
/// line-search evaluation, each tree expansion or batch of children, each
/// multi-start start), never only between outer iterations, so it returns
/// within the limit plus a small overshoot (README, *Time limits*).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Deadline(Option<Instant>);

impl Deadline {
    /// No deadline.
    pub const NONE: Deadline = Deadline(None);

    /// `limit` from now (`None`: no deadline; a limit too large to
    /// represent is no deadline either).
    pub fn after(limit: Option<Duration>) -> Self {
        Deadline(limit.and_then(|d| Instant::now().checked_add(d)))
    }

    /// The deadline at `t`.
    pub fn at(t: Instant) -> Self {
        Deadline(Some(t))
    }

    /// The instant, if any.
    pub fn instant(self) -> Option<Instant> {
        self.0
    }

    /// Whether a deadline is set.
    pub fn is_set(self) -> bool {
        self.0.is_some()
    }

    /// Whether the deadline has passed (never, without one) or the current
    /// thread's cancel flag is raised.
    #[inline]
    pub fn expired(self) -> bool {
        cancelled() || self.0.is_some_and(|t| Instant::now() >= t)
    }

    /// Time left (zero once expired; `None` without a deadline).
    pub fn remaining(self) -> Option<Duration> {
        self.0.map(|t| t.saturating_duration_since(Instant::now()))
    }

    /// The earlier of two deadlines.
    pub fn min(self, other: Deadline) -> Deadline {
        match (self.0, other.0) {
            (Some(a), Some(b)) => Deadline(Some(a.min(b))),
            (a, b) => Deadline(a.or(b)),
        }
    }

    /// The deadline `fraction` (in `[0, 1]`) of the way from now to this
    /// one: a share of the time left for one phase of a solver. Without a
    /// deadline, none.
    pub fn share(self, fraction: f64) -> Deadline {
        match self.remaining() {
            Some(left) => {
                let f = fraction.clamp(0.0, 1.0);
                Deadline::after(Some(left.mul_f64(f)))
            }
            None => Deadline::NONE,
        }
    }
}

/// Checks a time limit: finite and `> 0` (as a [`Duration`], only `> 0`).
pub fn check_time_limit(
    key: &str,
    limit: Option<Duration>,
) -> Result<(), crate::error::InputError> {
    if limit.is_some_and(|t| t.is_zero()) {
        return Err(crate::error::InputError::new(key, "must be > 0"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_raised_cancel_flag_expires_every_deadline_of_its_thread_only() {
        let flag = Arc::new(AtomicBool::new(false));
        let far = Deadline::after(Some(Duration::from_secs(3600)));
        let old = set_cancel_flag(Some(flag.clone()));
        assert!(!far.expired() && !Deadline::NONE.expired());
        flag.store(true, Ordering::Relaxed);
        assert!(far.expired() && Deadline::NONE.expired());
        // Another thread without the flag is unaffected.
        let other = std::thread::spawn(move || far.expired() || Deadline::NONE.expired());
        assert!(!other.join().unwrap());
        set_cancel_flag(old);
        assert!(!Deadline::NONE.expired());
    }
}

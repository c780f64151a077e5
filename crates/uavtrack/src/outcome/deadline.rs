//! The one clock of every solver: a wall-clock [`Deadline`].

use std::time::{Duration, Instant};

/// A point in (monotonic) wall-clock time after which a solver stops and
/// returns its best plan so far with status
/// [`super::SolveStatus::TimeLimit`]; or no deadline at all.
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

    /// Whether the deadline has passed (never, without one).
    #[inline]
    pub fn expired(self) -> bool {
        self.0.is_some_and(|t| Instant::now() >= t)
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

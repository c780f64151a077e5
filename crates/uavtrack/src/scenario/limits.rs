//! Every size and magnitude limit of scenario and plan input, in one place.
//!
//! The parser ([`crate::Scenario::from_toml_str`]) and the plan parser
//! ([`crate::Plan::from_json_str`]) check these before any work starts; a
//! value outside them is an [`crate::InputError`] naming the key and the
//! limit, e.g. `horizon: must be <= 1000, got 4611686018427387904`.
//!
//! # Sizes
//!
//! The objective's workspace holds, per step, one offset and one `R⁻¹` per
//! (target, UAV) pair (48 bytes) and one posterior and gain per target (144
//! bytes); the continuous solvers keep a few vectors of `2 H n_uav` numbers.
//! [`MAX_PAIR_STEPS`] bounds `H · n_uav · n_target` so that one objective
//! stays below about 300 MB whatever the mix; the separate caps on `H`, UAVs,
//! targets and levels bound what the parser itself allocates.
//!
//! # Magnitudes: why every accepted scenario stays finite
//!
//! A finite value can still overflow when it is squared or multiplied over
//! `H` steps (`pos_std = 1e300` squares to `inf`). The ranges below bound
//! every quantity the objective, its gradient, the tree and the closed loop
//! compute:
//!
//! - ground positions start within `|x|, |y| <= MAX_POSITION` (1e9 m) and move
//!   at most `MAX_SPEED · MAX_DT · MAX_HORIZON` = 1e11 m, plus as much
//!   again with a wind of `|vx|, |vy| <= MAX_SPEED`, so every offset and
//!   slant range `ρ` is below 3e13 m;
//! - measurement standard deviations `σ = floor + noise · ρ` are then below
//!   `1e12 + 1e12 · 3e13 ≈ 3e25` m, so `R` entries stay below 1e51 and
//!   `det R`, `det (G Pp Gᵀ + R)` below 1e103;
//! - prior variances are at most `MAX_STD² = 1e24`; over `H T <= 1e9 s` the
//!   predicted position variance grows by at most `(H T)² σ_v² + q (H T)³`
//!   ≤ 1e42 + 1e39, so `J <= H · n_target · 1e51 <= 1e57`;
//! - from below, the smallest measurement standard deviation
//!   `floor + min(range_noise, bearing_noise) · altitude` must be at least
//!   [`MIN_SENSOR_STD`] (1e-12 m), so `R⁻¹ <= 1e24` and `R` never becomes
//!   singular through underflow; speeds are at least [`MIN_SPEED`] and banks
//!   at most [`MAX_BANK_DEG`], so a turn `g T tan φ / V` and its derivatives
//!   (`/V²`, `sec² φ`) stay below 1e18.
//!
//! The largest intermediate (the adjoint's `S̄ = (P Gᵀ)ᵀ P̄ (P Gᵀ)`) stays
//! below about 1e130, far from `f64::MAX ≈ 1.8e308`; the margin absorbs the
//! sums over UAVs, targets and steps. These bounds are tested at their
//! corners (`tests/fuzz_parsers.rs`): a scenario with every value at a
//! limit has a finite objective and gradient.
//!
//! The ranges are far wider than any aircraft scenario needs (positions of
//! 1e9 m are 2.6 times the Earth–Moon distance); they exist to turn
//! overflow into an input error, not to judge what is plausible.
//!
//! One conditioning limit is checked too: the ratio of a sensor's two
//! standard deviations over the slant ranges the horizon can reach
//! ([`MAX_SENSOR_ANISOTROPY`]), because `R` is formed and inverted with a
//! cancellation that would otherwise return a zero or negative eigenvalue.
//! Other ill-conditioning is valid input: a prior of 1e12 next to a sensor
//! noise of 1e-12 loses digits in the Kalman update but stays finite (the
//! CLI's `tests/hostile.rs` runs every solver on it); a solver that meets a
//! non-finite number reports a numerical error, not an input error.

/// Largest horizon `H` (steps), from the scenario's `horizon` or an override
/// ([`crate::Scenario::with_horizon`], the CLI's `--horizon`): the one limit
/// of [`crate::limits::MAX_HORIZON`] (the local solver's dense model).
pub const MAX_HORIZON: usize = crate::limits::MAX_HORIZON;

/// Largest number of `[[uav]]` tables.
pub const MAX_UAVS: usize = 1_000;

/// Largest number of `[[target]]` tables.
pub const MAX_TARGETS: usize = 1_000;

/// Largest `H · n_uav · n_target`: the objective's workspace grows with it
/// (about 265 bytes each at worst, so at most about 265 MB).
pub const MAX_PAIR_STEPS: usize = 1_000_000;

/// Largest number of `[[obstacle]]` tables (every line-of-sight test
/// visits each occluder; every constraint check each no-fly disc).
pub const MAX_OBSTACLES: usize = 1_000;

/// Bound on an obstacle's `radius` and on `constraints.min_separation` (m),
/// the scale of [`MAX_POSITION`].
pub const MAX_DISTANCE: f64 = 1e9;

/// Largest `clutter_rate` of a sensor (mean false alarms per scan, spec
/// §10): the closed loop holds one scan's false alarms and its assignment
/// matrix in memory.
pub const MAX_CLUTTER_RATE: f64 = 1000.0;

/// Largest number of levels in each `[discrete]` list (`accels`,
/// `banks_deg`); the tree searches bound the joint branching separately.
pub const MAX_LEVELS: usize = 1_024;

/// Largest scenario text (bytes): well above any file with [`MAX_UAVS`]
/// UAVs and [`MAX_TARGETS`] targets (about 400 KB).
pub const MAX_SCENARIO_BYTES: usize = 1 << 20;

/// Largest plan JSON text (bytes): a plan of [`MAX_PAIR_STEPS`] controls
/// written as `{"accel": ..., "bank_deg": ...}` with 17-digit numbers.
pub const MAX_PLAN_BYTES: usize = 1 << 26;

/// Longest scenario `name` (bytes); control characters are refused too
/// (the name is printed in tables, titles and CSV files).
pub const MAX_NAME_BYTES: usize = 256;

/// Bound on `|x|`, `|y|` of every UAV and target (m).
pub const MAX_POSITION: f64 = 1e9;

/// Bound on speeds: `speed_max` of a UAV and `|vx|`, `|vy|` of a target (m/s).
pub const MAX_SPEED: f64 = 1e4;

/// Smallest `speed_min` (m/s): the turn `g T tan φ / V` and its derivative
/// `∝ 1/V²` stay finite.
pub const MIN_SPEED: f64 = 1e-3;

/// Bound on `accel_max` (m/s²).
pub const MAX_ACCEL: f64 = 1e4;

/// Bound on `bank_max_deg` (degrees): `tan φ <= 5730`, `sec² φ <= 3.3e7`.
/// (The specification asks `< 90`; 89.99 keeps the turn rate bounded.)
pub const MAX_BANK_DEG: f64 = 89.99;

/// Bound on `|heading_deg|` (degrees): beyond, the heading in radians loses
/// the precision of an angle.
pub const MAX_HEADING_DEG: f64 = 1e6;

/// Smallest step length `dt` (s).
pub const MIN_DT: f64 = 1e-6;

/// Largest step length `dt` (s).
pub const MAX_DT: f64 = 1e4;

/// Largest `gravity` (m/s²); it must also be > 0.
pub const MAX_GRAVITY: f64 = 1e3;

/// Smallest `altitude` (m); it must be > 0 for the sensor model.
pub const MIN_ALTITUDE: f64 = 1e-6;

/// Largest `altitude` (m).
pub const MAX_ALTITUDE: f64 = 1e9;

/// Smallest `pos_std` / `vel_std` of a target prior.
pub const MIN_STD: f64 = 1e-12;

/// Largest `pos_std` / `vel_std` of a target prior.
pub const MAX_STD: f64 = 1e12;

/// Largest `process_noise`, `range_noise`, `bearing_noise` and `floor`
/// (each may be 0).
pub const MAX_NOISE: f64 = 1e12;

/// Largest ratio of a sensor's two standard deviations, `max(σ_a/σ_c,
/// σ_c/σ_a)`, over every slant range the horizon can reach (from the
/// altitude to the farthest target the UAV can be from after `H` steps at
/// `speed_max`). `R = σ_c² I + (σ_a² − σ_c²) d dᵀ/ρ²` and its determinant
/// are computed with a cancellation whose relative error is about
/// `ε (σ_a/σ_c)²`; at 1e6 the smaller eigenvalue keeps about four digits,
/// beyond 1e8 it may come out zero or negative.
pub const MAX_SENSOR_ANISOTROPY: f64 = 1e6;

/// Smallest measurement standard deviation a sensor may reach,
/// `floor + min(range_noise, bearing_noise) · altitude` (m): `R` stays
/// invertible.
pub const MIN_SENSOR_STD: f64 = 1e-12;

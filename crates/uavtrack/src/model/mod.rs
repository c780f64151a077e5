//! Motion and sensor models (spec §1–2).
//!
//! * [`physics`] — the one UAV step and the one sensor observation, with
//!   the environment (step length, gravity);
//! * [`uav`] — the UAV's state, control and limits;
//! * [`target`] — the nearly-constant-velocity target model `χ' = F χ + v`;
//! * [`environment`] — wind, occluding and no-fly discs, separation (spec §9);
//! * [`sensor`] — the range/bearing position sensor whose covariance `R`
//!   grows with slant range.

pub mod environment;
pub mod physics;
pub mod sensor;
pub mod target;
pub mod uav;

pub use physics::{Physics, StepTrig};
pub use sensor::{Footprint, SensorParams, Sym2};
pub use target::TargetModel;
pub use uav::{Control, UavLimits, UavState};

//! Motion and sensor models (spec §1–2).
//!
//! * [`uav`] — the UAV's coordinated-turn kinematics with a speed clamp;
//! * [`target`] — the nearly-constant-velocity target model `χ' = F χ + v`;
//! * [`environment`] — wind, occluding and no-fly discs, separation (spec §9);
//! * [`sensor`] — the range/bearing position sensor whose covariance `R`
//!   grows with slant range.

pub mod environment;
pub mod sensor;
pub mod target;
pub mod uav;

pub use sensor::SensorParams;
pub use target::TargetModel;
pub use uav::{Control, UavLimits, UavState};

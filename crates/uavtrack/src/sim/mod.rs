//! Closed loop (receding horizon) and Monte Carlo (spec §5).

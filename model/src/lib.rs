//! rotorsim model crate: plants, controllers, integrators, scenarios, metrics and
//! identification. Pure Rust, no I/O.
//!
//! Data flow of one control period (see `ARCHITECTURE.md`):
//! reference → controller → mixer and saturation → actuator → plant (RK4) → log.

pub mod params;

pub mod campaign;
pub mod compare;
pub mod controller;
pub mod cosim;
pub mod disturbance;
pub mod dryden;
pub mod dual;
pub mod endurance;
pub mod health;
pub mod ident;
pub mod integrator;
pub mod metrics;
pub mod online_metrics;
pub mod quadrotor;
pub mod quantizer;
pub mod reference;
pub mod scenario;
pub mod sink;
pub mod stepper;
pub mod subnormal;
pub mod trms;
pub mod virtual_control;

pub use controller::{Controller, Setpoint, REGISTRY};
pub use params::{ParamTable, VarSpec};
pub use scenario::Scenario;
pub use stepper::{ClosedLoop, Plant, QuadPlant, StepStatus};

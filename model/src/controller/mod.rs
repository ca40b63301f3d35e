//! The controller interface and the list every front end selects from.
//!
//! Like the Crazyflie firmware's controller table: each controller implements
//! [`Controller`] (`init`, `update(setpoint, state) -> command`, `name`) and is
//! built by name from [`REGISTRY`]. The CLI, the FMUs and the bridge all go
//! through [`build`].
//!
//! Adding a controller is one file in this folder plus one line in the
//! `controllers!` list at the end of this file (see `registry.rs`).

pub mod parts;
pub mod registry;

use serde::{Deserialize, Serialize};

use crate::params::{ParamError, ParamTable, VarSpec};
use crate::quadrotor::QuadParams;
pub use registry::{build, index_of, lookup, names, ControllerEntry};

/// What the vehicle should do: position and yaw with analytic derivatives, and an
/// optional attitude (and thrust) override for attitude-only tasks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Setpoint {
    pub pos: [f64; 3],
    pub vel: [f64; 3],
    pub acc: [f64; 3],
    pub yaw: f64,
    pub yaw_rate: f64,
    pub yaw_acc: f64,
    /// When set, roll and pitch (and yaw) follow this instead of the position loop's
    /// attitude references; altitude is still held by the position loop.
    pub attitude: Option<AttitudeSetpoint>,
}

/// Attitude reference with its derivatives (roll, pitch, yaw).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct AttitudeSetpoint {
    pub angles: [f64; 3],
    pub rates: [f64; 3],
    pub accels: [f64; 3],
    /// Collective thrust U1 [N]; `None` keeps the altitude loop's thrust.
    pub thrust: Option<f64>,
}

impl Setpoint {
    pub fn hover(pos: [f64; 3], yaw: f64) -> Self {
        Setpoint {
            pos,
            yaw,
            ..Default::default()
        }
    }
}

/// What a controller sees at each control step.
#[derive(Clone, Copy, Debug)]
pub struct ControlInput<'a> {
    pub t: f64,
    /// Control period [s].
    pub dt: f64,
    pub setpoint: &'a Setpoint,
    /// Measured rigid-body state, in the order of `quadrotor::STATE_VARS`.
    pub state: &'a [f64; 12],
}

crate::param_table! {
    /// Settings shared by the cascaded controllers (attitude-reference extraction),
    /// the top level of the `[controller]` table.
    pub struct CommonSettings {
        tilt_max: "rad" = 0.6, [0.01, 1.5], fixed, "Tilt limit on the roll/pitch references (docs/model.md#virtual-control)";
        attitude_filter_omega: "rad/s" = 40.0, [0.1, 1e4], fixed, "Natural frequency of the attitude-reference command filter (docs/model.md#command-filter)";
    }
}

impl Copy for CommonSettings {}

impl CommonSettings {
    /// Validate both settings; the error names `controller.<field>`.
    pub fn validate(&self) -> Result<(), ParamError> {
        ParamTable::validate(self, "controller")
    }
}

impl ControllerConfig {
    pub fn common(&self) -> CommonSettings {
        CommonSettings {
            tilt_max: self.tilt_max,
            attitude_filter_omega: self.attitude_filter_omega,
        }
    }
}

/// Everything a controller may know about the vehicle when it is built.
#[derive(Clone, Debug)]
pub struct ControllerContext {
    /// The controller's (nominal) model of the plant; parameter-change events do
    /// not reach it.
    pub nominal: QuadParams,
    pub control_dt: f64,
    /// Seed for any random initialisation (network weights).
    pub seed: u64,
}

/// The controller interface (cf. the Crazyflie controller table).
pub trait Controller: Send {
    /// Registry name.
    fn name(&self) -> &'static str;
    /// Return to the initial state (weights, adaptive gains, filters).
    fn init(&mut self);
    /// One control step: the requested wrench [U1, U2, U3, U4] (N, N m).
    fn update(&mut self, input: &ControlInput) -> [f64; 4];
    /// Attitude reference (phi_d, theta_d, psi_d) used at the last update.
    fn attitude_reference(&self) -> [f64; 3];
    /// Names, units and descriptions of the internal signals.
    fn signal_vars(&self) -> &'static [VarSpec];
    /// Values of the internal signals at the last update, same order.
    fn signals(&self) -> &[f64];
    /// Gain table (the variable table of this controller's config).
    fn gain_vars(&self) -> &'static [VarSpec];
    fn gain(&self, index: usize) -> Option<f64>;
    /// Change a gain at run time (tunable ones take effect at the next step).
    fn set_gain(&mut self, index: usize, value: f64) -> Result<(), ParamError>;
    fn boxed_clone(&self) -> Box<dyn Controller>;
    /// The complete internal state as bytes (FMU state serialisation); exact.
    fn save_state(&self) -> Vec<u8>;
    fn load_state(&mut self, bytes: &[u8]) -> Result<(), String>;
}

impl Clone for Box<dyn Controller> {
    fn clone(&self) -> Self {
        self.boxed_clone()
    }
}

/// Wrap an angle to (-pi, pi].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::PI;
    let mut w = a % (2.0 * PI);
    if w > PI {
        w -= 2.0 * PI;
    } else if w <= -PI {
        w += 2.0 * PI;
    }
    w
}

/// (e, ė) of attitude axis `i` (0 roll, 1 pitch, 2 yaw, wrapped) for the target
/// (value, rate, acceleration).
#[inline]
pub fn axis_errors(target: (f64, f64, f64), x: &[f64; 12], i: usize) -> (f64, f64) {
    let e = target.0 - x[3 + i];
    let e = if i == 2 { wrap_angle(e) } else { e };
    (e, target.1 - x[9 + i])
}

/// What every controller file imports (`use super::prelude::*;`).
pub mod prelude {
    pub use super::parts::cascade::{Cascade, CascadeLaw, CascadeParts};
    pub use super::parts::position_loop::AttitudeShaper;
    pub use super::{
        axis_errors, wrap_angle, CommonSettings, ControlInput, Controller, ControllerConfig,
        ControllerContext,
    };
    pub use crate::params::VarSpec;
    pub use crate::quadrotor::QuadParams;
    pub use crate::{param_table, signal_table};
    pub use serde::{Deserialize, Serialize};
}

/// The registry name of the default controller (CLI, FMU, bridge).
pub const DEFAULT_CONTROLLER: &str = dual_nn_smc::NAME;

// The controller list: `module: "registry-name"`, one line per controller, in
// registry order. Append only: the index is the FMU's `controller` parameter.
crate::controllers! {
    dual_nn_smc: "dual-nn-smc",
    pd: "pd",
    elm_smc: "elm-smc",
    smc: "smc",
    bp_nn_smc: "bp-nn-smc",
    fuzzy_dsc: "fuzzy-dsc",
    lqr: "lqr",
    backstepping_smc: "backstepping-smc",
    px4_cascade: "px4-cascade",
    se3_geometric: "se3-geometric",
    seed001_pd: "seed001-pd",
    #[cfg(feature = "dummy-controller")]
    dummy: "dummy",
}

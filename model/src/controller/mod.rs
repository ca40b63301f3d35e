//! The controller interface and the registry every front end selects from.
//!
//! Like the Crazyflie firmware's controller table: each controller implements
//! [`Controller`] (`init`, `update(setpoint, state) -> command`, `name`) and is
//! built by name from [`REGISTRY`]. The CLI, the FMUs and the bridge all go
//! through [`build`].

pub mod dual_nn_smc;
pub mod pd;

// seeds 001/002 controllers and their helpers (issue 5)
pub mod backstepping_smc;
pub mod bp_nn_smc;
pub mod elm_smc;
pub mod fuzzy_dsc;
pub mod lqr;
pub mod lyapunov;
pub mod observer;
pub mod position_loop;
pub mod rbf;
pub mod riccati;
pub mod robust_adaptive;
pub mod smc;

use serde::{Deserialize, Serialize};

use crate::params::{ParamError, ParamTable, VarSpec};
use crate::quadrotor::QuadParams;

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

/// Settings shared by the cascaded controllers (attitude-reference extraction).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CommonSettings {
    /// Tilt limit on the roll/pitch references [rad] (SPEC §2 guard).
    pub tilt_max: f64,
    /// Natural frequency of the attitude-reference command filter [rad/s] (SPEC §3 choice 3).
    pub attitude_filter_omega: f64,
}

impl Default for CommonSettings {
    fn default() -> Self {
        CommonSettings {
            tilt_max: 0.6,
            attitude_filter_omega: 40.0,
        }
    }
}

/// The `[controller]` table of a scenario: which controller, and every
/// controller's gains (only the selected one is used).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    /// Registry name, e.g. `dual-nn-smc`.
    pub name: String,
    /// Tilt limit on the roll/pitch references [rad] (SPEC §2 guard).
    pub tilt_max: f64,
    /// Natural frequency of the attitude-reference command filter [rad/s] (SPEC §3 choice 3).
    pub attitude_filter_omega: f64,
    #[serde(rename = "dual-nn-smc")]
    pub dual_nn_smc: dual_nn_smc::DualNnSmcGains,
    pub pd: pd::PdGains,
    #[serde(rename = "elm-smc")]
    pub elm_smc: elm_smc::ElmSmcGains,
    pub smc: smc::SmcGains,
    #[serde(rename = "bp-nn-smc")]
    pub bp_nn_smc: bp_nn_smc::BpNnSmcGains,
    #[serde(rename = "fuzzy-dsc")]
    pub fuzzy_dsc: fuzzy_dsc::FuzzyDscGains,
    pub lqr: lqr::LqrGains,
    #[serde(rename = "backstepping-smc")]
    pub backstepping_smc: backstepping_smc::BacksteppingSmcGains,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig {
            name: "dual-nn-smc".into(),
            tilt_max: CommonSettings::default().tilt_max,
            attitude_filter_omega: CommonSettings::default().attitude_filter_omega,
            dual_nn_smc: Default::default(),
            pd: Default::default(),
            elm_smc: Default::default(),
            smc: Default::default(),
            bp_nn_smc: Default::default(),
            fuzzy_dsc: Default::default(),
            lqr: Default::default(),
            backstepping_smc: Default::default(),
        }
    }
}

impl ControllerConfig {
    pub fn common(&self) -> CommonSettings {
        CommonSettings {
            tilt_max: self.tilt_max,
            attitude_filter_omega: self.attitude_filter_omega,
        }
    }

    /// Validate the selected name and every gain table; errors name the field.
    pub fn validate(&self) -> Result<(), ParamError> {
        if lookup(&self.name).is_none() {
            return Err(ParamError {
                field: "controller.name".into(),
                message: format!(
                    "unknown controller `{}`; known: {}",
                    self.name,
                    names().collect::<Vec<_>>().join(", ")
                ),
            });
        }
        let c = self.common();
        for (name, v, lo, hi) in [
            ("tilt_max", c.tilt_max, 0.01, 1.5),
            ("attitude_filter_omega", c.attitude_filter_omega, 0.1, 1e4),
        ] {
            if !v.is_finite() || v < lo || v > hi {
                return Err(ParamError {
                    field: format!("controller.{name}"),
                    message: format!("{v} is out of range [{lo}, {hi}]"),
                });
            }
        }
        self.dual_nn_smc.validate("controller.dual-nn-smc")?;
        self.pd.validate("controller.pd")?;
        self.elm_smc.validate("controller.elm-smc")?;
        self.smc.validate("controller.smc")?;
        self.bp_nn_smc.validate("controller.bp-nn-smc")?;
        self.fuzzy_dsc.validate("controller.fuzzy-dsc")?;
        self.lqr.validate("controller.lqr")?;
        self.backstepping_smc
            .validate("controller.backstepping-smc")?;
        Ok(())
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

/// One registry entry.
pub struct ControllerEntry {
    pub name: &'static str,
    pub summary: &'static str,
    pub source: &'static str,
    pub build: fn(&ControllerConfig, &ControllerContext) -> Box<dyn Controller>,
}

/// The registry. Order is stable: the index is the FMU's `controller` parameter.
pub const REGISTRY: &[ControllerEntry] = &[
    ControllerEntry {
        name: dual_nn_smc::NAME,
        summary: "Dual-neural-network adaptive sliding-mode control",
        source: "seed 000 (Boudjedir et al. 2012), SPEC §3",
        build: dual_nn_smc::build,
    },
    ControllerEntry {
        name: pd::NAME,
        summary: "Cascaded PD with model-based feed-forward (sanity baseline)",
        source: "rotorsim baseline; PD of seed 001",
        build: pd::build,
    },
    ControllerEntry {
        name: elm_smc::NAME,
        summary: "ELM-assisted SMC: PD position, backstepping altitude, RBF-ELM attitude with Lyapunov-adapted output weights",
        source: "seed 001, SPEC §4",
        build: elm_smc::build,
    },
    ControllerEntry {
        name: smc::NAME,
        summary: "Standard sliding-mode attitude control with a boundary layer (seed-001 outer loop)",
        source: "seed 001 baseline",
        build: smc::build,
    },
    ControllerEntry {
        name: bp_nn_smc::NAME,
        summary: "SMC with a back-propagation-trained RBF network (same size and initial parameters as the ELM)",
        source: "seed 001 baseline",
        build: bp_nn_smc::build,
    },
    ControllerEntry {
        name: fuzzy_dsc::NAME,
        summary: "Adaptive fuzzy dynamic surface control with a high-gain velocity observer",
        source: "seed 002, SPEC §5",
        build: fuzzy_dsc::build,
    },
    ControllerEntry {
        name: lqr::NAME,
        summary: "LQR on the hover linearisation (CARE solved at build time)",
        source: "seed 002 baseline",
        build: lqr::build,
    },
    ControllerEntry {
        name: backstepping_smc::NAME,
        summary: "Backstepping sliding-mode control with nominal-model compensation",
        source: "seed 002 baseline (its ref. [36])",
        build: backstepping_smc::build,
    },
];

pub fn lookup(name: &str) -> Option<&'static ControllerEntry> {
    REGISTRY.iter().find(|e| e.name == name)
}

pub fn index_of(name: &str) -> Option<usize> {
    REGISTRY.iter().position(|e| e.name == name)
}

pub fn names() -> impl Iterator<Item = &'static str> {
    REGISTRY.iter().map(|e| e.name)
}

/// Build the controller `cfg.name` (validated first).
pub fn build(
    cfg: &ControllerConfig,
    ctx: &ControllerContext,
) -> Result<Box<dyn Controller>, ParamError> {
    cfg.validate()?;
    let entry = lookup(&cfg.name).expect("validated above");
    Ok((entry.build)(cfg, ctx))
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

/// The state save/restore and gain plumbing every controller shares: bincode of
/// the whole (serde) controller struct, and the gain table of its `gains` field.
#[macro_export]
macro_rules! controller_common {
    ($gains:ty) => {
        fn gain_vars(&self) -> &'static [$crate::params::VarSpec] {
            <$gains as $crate::params::ParamTable>::VARS
        }
        fn gain(&self, index: usize) -> Option<f64> {
            $crate::params::ParamTable::get(&self.gains, index)
        }
        fn set_gain(&mut self, index: usize, value: f64) -> Result<(), $crate::params::ParamError> {
            $crate::params::ParamTable::set_checked(&mut self.gains, index, value, "controller")
        }
        fn boxed_clone(&self) -> Box<dyn $crate::controller::Controller> {
            Box::new(self.clone())
        }
        fn save_state(&self) -> Vec<u8> {
            bincode::serialize(self).expect("controller state serialises")
        }
        fn load_state(&mut self, bytes: &[u8]) -> Result<(), String> {
            *self =
                bincode::deserialize(bytes).map_err(|e| format!("bad controller state: {e}"))?;
            Ok(())
        }
    };
}

//! The vehicle's parameter table: the PX4 names clients read, then rotorsim's
//! own parameters derived from the variable tables (controller gains, plant).
//!
//! Naming (MAVLink param ids are at most 16 characters):
//! - controller gain `name` → `RC_` + `NAME` upper-cased;
//! - plant parameter `name` → `RP_` + `NAME` upper-cased;
//! - if that is longer than 16 characters, the underscore-separated words of
//!   the variable name are shortened to their first letter, from the left, until
//!   it fits (`kappa_gamma_theta` → `RC_K_GAMMA_THETA`); a unit test proves the
//!   ids unique.

use rotorsim_model::params::VarSpec;

pub const MAX_ID: usize = 16;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real32,
    Int32,
}

/// Where a parameter's value lives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// Held in the table (PX4 emulation parameters).
    Own,
    /// Controller gain `i` of the selected controller's variable table.
    Gain(usize),
    /// Plant parameter `i` of `QuadParams::VARS`.
    Plant(usize),
}

#[derive(Clone, Debug)]
pub struct Param {
    pub id: String,
    pub kind: Kind,
    pub value: f64,
    pub min: f64,
    pub max: f64,
    pub tunable: bool,
    pub source: Source,
    pub description: &'static str,
}

/// PX4 parameters emulated (name, kind, default, min, max, description).
pub const PX4_PARAMS: &[(&str, Kind, f64, f64, f64, &str)] = &[
    (
        "MIS_TAKEOFF_ALT",
        Kind::Real32,
        2.5,
        0.5,
        100.0,
        "Take-off altitude above home, and the lowest one a take-off climbs to [m]",
    ),
    (
        "COM_OF_LOSS_T",
        Kind::Real32,
        1.0,
        0.0,
        60.0,
        "Offboard set-point loss timeout [s]",
    ),
    (
        "COM_DISARM_LAND",
        Kind::Real32,
        2.0,
        -1.0,
        20.0,
        "Disarm this long after landing [s] (-1 off)",
    ),
    (
        "COM_DISARM_PRFLT",
        Kind::Real32,
        10.0,
        -1.0,
        100.0,
        "Disarm this long after arming without take-off [s]",
    ),
    (
        "COM_DL_LOSS_T",
        Kind::Int32,
        10.0,
        5.0,
        300.0,
        "GCS heartbeat loss timeout [s]",
    ),
    (
        "NAV_DLL_ACT",
        Kind::Int32,
        0.0,
        0.0,
        3.0,
        "GCS link loss action: 0 off, 1 hold, 3 land",
    ),
    (
        "RTL_RETURN_ALT",
        Kind::Real32,
        30.0,
        0.0,
        150.0,
        "Return altitude above home [m]",
    ),
    (
        "NAV_ACC_RAD",
        Kind::Real32,
        1.0,
        0.05,
        200.0,
        "Mission acceptance radius [m]",
    ),
    (
        "MPC_XY_VEL_MAX",
        Kind::Real32,
        3.0,
        0.1,
        20.0,
        "Horizontal speed limit of the reference [m/s]",
    ),
    (
        "MPC_Z_VEL_MAX_UP",
        Kind::Real32,
        1.5,
        0.1,
        8.0,
        "Climb speed limit [m/s]",
    ),
    (
        "MPC_Z_VEL_MAX_DN",
        Kind::Real32,
        1.0,
        0.1,
        4.0,
        "Descent speed limit [m/s]",
    ),
    (
        "MPC_LAND_SPEED",
        Kind::Real32,
        0.7,
        0.1,
        2.0,
        "Landing descent speed [m/s]",
    ),
    (
        "GF_MAX_HOR_DIST",
        Kind::Real32,
        200.0,
        0.0,
        10000.0,
        "Geofence radius around home [m] (0 off)",
    ),
    (
        "GF_MAX_VER_DIST",
        Kind::Real32,
        100.0,
        0.0,
        10000.0,
        "Geofence maximum altitude above home [m] (0 off)",
    ),
    (
        "GF_ACTION",
        Kind::Int32,
        2.0,
        0.0,
        5.0,
        "Geofence breach action: 0 none, 1 warning, 2 hold, 3 return, 4 terminate, 5 land",
    ),
    (
        "MAV_SYS_ID",
        Kind::Int32,
        1.0,
        1.0,
        255.0,
        "MAVLink system id (set at start: --instance N gives N + 1; a write of another value is refused)",
    ),
    (
        "BAT1_N_CELLS",
        Kind::Int32,
        4.0,
        1.0,
        16.0,
        "Battery cells in series",
    ),
    (
        "BAT1_CAPACITY",
        Kind::Real32,
        5000.0,
        100.0,
        100000.0,
        "Battery capacity [mAh]",
    ),
    (
        "BAT_LOW_THR",
        Kind::Real32,
        0.15,
        0.12,
        0.4,
        "Battery low below this state of charge [0..1]",
    ),
    (
        "BAT_CRIT_THR",
        Kind::Real32,
        0.07,
        0.05,
        0.1,
        "Battery critical below this state of charge [0..1]",
    ),
    (
        "BAT_EMERGEN_THR",
        Kind::Real32,
        0.05,
        0.03,
        0.07,
        "Battery emergency below this state of charge [0..1]",
    ),
    (
        "COM_LOW_BAT_ACT",
        Kind::Int32,
        0.0,
        0.0,
        3.0,
        "Battery failsafe: 0 warning, 2 land, 3 return at critical and land at emergency (1 return)",
    ),
];

/// The MAVLink id of a variable-table entry under `prefix` (see the module doc).
pub fn param_id(prefix: &str, name: &str) -> String {
    let mut words: Vec<String> = name.split('_').map(|w| w.to_ascii_uppercase()).collect();
    let build = |w: &[String]| format!("{prefix}{}", w.join("_"));
    let mut id = build(&words);
    let mut k = 0;
    while id.len() > MAX_ID && k + 1 < words.len() {
        words[k].truncate(1);
        id = build(&words);
        k += 1;
    }
    id.truncate(MAX_ID);
    id
}

pub struct ParamStore {
    pub params: Vec<Param>,
}

impl ParamStore {
    pub fn new(
        gains: &'static [VarSpec],
        gain_values: &[f64],
        plant: &'static [VarSpec],
        plant_values: &[f64],
    ) -> Self {
        let mut params: Vec<Param> = PX4_PARAMS
            .iter()
            .map(|&(id, kind, v, min, max, d)| Param {
                id: id.to_string(),
                kind,
                value: v,
                min,
                max,
                tunable: true,
                source: Source::Own,
                description: d,
            })
            .collect();
        for (i, s) in gains.iter().enumerate() {
            params.push(Param {
                id: param_id("RC_", s.name),
                kind: Kind::Real32,
                value: gain_values[i],
                min: s.min,
                max: s.max,
                tunable: s.tunable,
                source: Source::Gain(i),
                description: s.description,
            });
        }
        for (i, s) in plant.iter().enumerate() {
            params.push(Param {
                id: param_id("RP_", s.name),
                kind: Kind::Real32,
                value: plant_values[i],
                min: s.min,
                max: s.max,
                tunable: s.tunable,
                source: Source::Plant(i),
                description: s.description,
            });
        }
        ParamStore { params }
    }

    pub fn index_of(&self, id: &str) -> Option<usize> {
        self.params.iter().position(|p| p.id == id)
    }

    /// Value of an own (PX4) parameter by name.
    pub fn get(&self, id: &str) -> f64 {
        self.index_of(id)
            .map(|i| self.params[i].value)
            .unwrap_or(f64::NAN)
    }

    pub fn set_own(&mut self, id: &str, v: f64) {
        if let Some(i) = self.index_of(id) {
            self.params[i].value = v;
        }
    }

    /// Wire value: REAL32 as is, INT32 stored bit-for-bit (PARAM_ENCODE_BYTEWISE).
    pub fn wire_value(&self, i: usize) -> f32 {
        let p = &self.params[i];
        match p.kind {
            Kind::Real32 => p.value as f32,
            Kind::Int32 => f32::from_bits(p.value as i32 as u32),
        }
    }

    /// Decode a PARAM_SET value for parameter `i`. A REAL32 is the shortest
    /// decimal that rounds to it, the number the user typed: 0.12 arrives as the
    /// float32 0.11999999731779099, which was below a minimum of 0.12 and
    /// refused ("BAT_LOW_THR=0.12 refused: range [0.12, 0.4]").
    pub fn decode_wire(&self, i: usize, v: f32) -> f64 {
        match self.params[i].kind {
            Kind::Real32 => format!("{v}").parse().unwrap_or(v as f64),
            Kind::Int32 => v.to_bits() as i32 as f64,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rotorsim_model::controller::{self, ControllerConfig, ControllerContext};
    use rotorsim_model::params::ParamTable;
    use rotorsim_model::quadrotor::QuadParams;

    #[test]
    fn ids_fit_and_are_unique_for_every_controller() {
        for e in controller::REGISTRY {
            let cfg = ControllerConfig {
                name: e.name.into(),
                ..Default::default()
            };
            let ctx = ControllerContext {
                nominal: QuadParams::default(),
                control_dt: 0.002,
                seed: 1,
            };
            let c = controller::build(&cfg, &ctx).unwrap();
            let gv: Vec<f64> = (0..c.gain_vars().len())
                .map(|i| c.gain(i).unwrap())
                .collect();
            let p = QuadParams::default();
            let pv: Vec<f64> = (0..QuadParams::VARS.len())
                .map(|i| p.get(i).unwrap())
                .collect();
            let s = ParamStore::new(c.gain_vars(), &gv, QuadParams::VARS, &pv);
            let mut ids: Vec<&str> = s.params.iter().map(|p| p.id.as_str()).collect();
            assert!(ids.iter().all(|i| i.len() <= MAX_ID));
            let n = ids.len();
            ids.sort();
            ids.dedup();
            assert_eq!(ids.len(), n, "duplicate ids for {}", e.name);
        }
        assert_eq!(param_id("RC_", "kappa_gamma_theta"), "RC_K_GAMMA_THETA");
        assert_eq!(param_id("RP_", "mass"), "RP_MASS");
    }

    #[test]
    fn int32_bytewise() {
        let p = QuadParams::default();
        let pv: Vec<f64> = (0..QuadParams::VARS.len())
            .map(|i| p.get(i).unwrap())
            .collect();
        let mut s = ParamStore::new(&[], &[], QuadParams::VARS, &pv);
        let i = s.index_of("NAV_DLL_ACT").unwrap();
        s.params[i].value = 3.0;
        let w = s.wire_value(i);
        assert_eq!(w.to_bits(), 3);
        assert_eq!(s.decode_wire(i, w), 3.0);
    }
}

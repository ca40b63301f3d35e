//! The MAVLink parameter protocol (PARAM_REQUEST_LIST, PARAM_REQUEST_READ,
//! PARAM_SET, PARAM_VALUE) over the parameter table of `crate::params`.

use mavlink::dialects::common::*;

use super::Vehicle;
use crate::codec::inc;
use crate::params::{Kind, Source};
use rotorsim_model::controller;
use rotorsim_model::params::{Num, ParamError, ParamTable};

/// A PARAM_SET value as the client wrote it, compactly: a REAL32 by its
/// shortest `f32` form, in exponent notation when very large or small
/// (`1e30`, not 31 digits), an INT32 as an integer.
fn wire_text(kind: Kind, v: f64) -> String {
    match kind {
        Kind::Int32 => format!("{v}"),
        Kind::Real32 => {
            let f = v as f32;
            let a = f.abs();
            if a == 0.0 || !a.is_finite() || (1e-4..1e16).contains(&a) {
                format!("{f}")
            } else {
                format!("{f:e}")
            }
        }
    }
}

/// The MAVLink type a parameter of this kind is sent and set as.
fn wire_type(kind: Kind) -> MavParamType {
    match kind {
        Kind::Real32 => MavParamType::MAV_PARAM_TYPE_REAL32,
        Kind::Int32 => MavParamType::MAV_PARAM_TYPE_INT32,
    }
}

/// `REAL32` for `MAV_PARAM_TYPE_REAL32`.
fn type_name(t: MavParamType) -> String {
    format!("{t:?}")
        .trim_start_matches("MAV_PARAM_TYPE_")
        .to_string()
}

impl Vehicle {
    /// The PARAM_* requests (the dispatch sends only these).
    pub(super) fn on_param(&mut self, link: usize, msg: MavMessage) {
        match msg {
            MavMessage::PARAM_REQUEST_LIST(_) => {
                for i in 0..self.params.params.len() {
                    let pv = self.param_value(i);
                    self.send(Some(link), pv);
                }
            }
            MavMessage::PARAM_REQUEST_READ(r) => {
                let idx = if r.param_index >= 0 {
                    Some(r.param_index as usize).filter(|&i| i < self.params.params.len())
                } else {
                    r.param_id
                        .to_str()
                        .ok()
                        .and_then(|s| self.params.index_of(s))
                };
                if let Some(i) = idx {
                    let pv = self.param_value(i);
                    self.send(Some(link), pv);
                }
            }
            MavMessage::PARAM_SET(s) => self.param_set(&s),
            _ => {}
        }
    }

    fn param_value(&self, i: usize) -> MavMessage {
        let p = &self.params.params[i];
        MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
            param_value: self.params.wire_value(i),
            param_count: self.params.params.len() as u16,
            param_index: i as u16,
            param_id: p.id.as_str().into(),
            param_type: wire_type(p.kind),
        })
    }

    /// PARAM_SET: applied and echoed, or refused with the unchanged value echoed and
    /// the reason sent to the ground station as a STATUSTEXT (and logged).
    fn param_set(&mut self, s: &PARAM_SET_DATA) {
        let Ok(id) = s.param_id.to_str() else { return };
        let Some(i) = self.params.index_of(id) else {
            inc(&self.counters.rejected_values);
            self.text(
                MavSeverity::MAV_SEVERITY_ERROR,
                &format!("PARAM_SET: no parameter {id}"),
            );
            return;
        };
        let p = self.params.params[i].clone();
        let v = self.params.decode_wire(i, s.param_value);
        let shown = wire_text(p.kind, v);
        // a value of the other type would be read by bit-cast (the bytes of
        // INT32 100 as the float 1.4e-43): refused, as PX4 does
        let refused: Option<String> = if s.param_type != wire_type(p.kind) {
            Some(format!(
                "{id} refused: type {}, not {}",
                type_name(s.param_type),
                type_name(wire_type(p.kind))
            ))
        } else if !v.is_finite() {
            Some(format!("{id}={shown} refused: not a number"))
        } else if v < p.min || v > p.max {
            Some(format!(
                "{id}={shown} refused: range [{}, {}]",
                Num(p.min),
                Num(p.max)
            ))
        } else if !p.tunable {
            Some(format!("{id}={shown} refused: fixed parameter"))
        } else if id == "MAV_SYS_ID" && v != p.value {
            // PX4 takes a new id at its reboot; this vehicle's id is its UDP
            // identity, chosen by the command line (a write was stored, read back
            // and never applied, also after a reboot)
            Some(format!("{id}={shown} refused: set at start (--instance)"))
        } else {
            let set = match p.source {
                Source::Own => Ok(()),
                Source::Gain(k) => self.set_gain(k, v),
                Source::Plant(k) => self.set_plant(k, v),
            };
            set.err()
                .map(|e| format!("{id}={shown} refused: {}", e.message))
        };
        match refused {
            None => {
                self.params.params[i].value = v;
                if id.starts_with("MPC_") {
                    self.apply_limits();
                }
                if matches!(p.source, Source::Plant(_)) {
                    self.warn_about_the_plant(id, v);
                }
            }
            Some(why) => {
                inc(&self.counters.rejected_values);
                self.text(MavSeverity::MAV_SEVERITY_ERROR, &why);
            }
        }
        // echo (new or unchanged) value to every link
        let pv = self.param_value(i);
        self.send(None, pv);
    }

    /// A controller gain; a bound is not set past the bound it pairs with.
    fn set_gain(&mut self, k: usize, v: f64) -> Result<(), ParamError> {
        let c = &self.cl.controller;
        let misordered = controller::registry::lookup(c.name()).and_then(|e| {
            let (lo, hi) = e.misordered(|i| {
                if i == k {
                    v
                } else {
                    c.gain(i).unwrap_or(f64::NAN)
                }
            })?;
            // (short: a STATUSTEXT holds 50 bytes)
            Some(if e.gain_vars.get(k).map(|g| g.name) == Some(lo) {
                format!("above {hi}")
            } else {
                format!("below {lo}")
            })
        });
        match misordered {
            None => self.cl.controller.set_gain(k, v),
            Some(message) => Err(ParamError {
                field: "controller".into(),
                message,
            }),
        }
    }

    /// A plant parameter; a drag too fast for the RK4 step is refused like a
    /// value out of range: past it a flight is numbers only.
    fn set_plant(&mut self, k: usize, v: f64) -> Result<(), ParamError> {
        let h = self.cl.control_dt / self.cl.substeps as f64;
        let Some(pp) = self.cl.plant.params_mut() else {
            return Err(ParamError {
                field: "plant".into(),
                message: "the plant is imported; its parameters are set by the map".into(),
            });
        };
        let mut next = pp.clone();
        next.set_checked(k, v, "plant")?;
        // (a STATUSTEXT holds 50 bytes: the short form)
        next.check_rk4_step(h).map_err(|_| ParamError {
            field: "plant".into(),
            message: format!("too fast for RK4 at {} s", Num(h)),
        })?;
        *pp = next;
        Ok(())
    }

    /// A plant parameter is the user's to set, also to a vehicle its rotors cannot
    /// lift (a take-off that fails is a test too) or to inertias no rigid body
    /// has (they are set one at a time, and the way from one body to another
    /// can pass through such a table); the ground station is told.
    fn warn_about_the_plant(&mut self, id: &str, v: f64) {
        let Some(p) = self.cl.plant.params() else {
            return;
        };
        let warning = if !p.can_hover() {
            let (need, max) = (p.hover_omega(), p.omega_max);
            format!("{id}={v}: cannot hover, {need:.0}>{max:.0} rad/s")
        } else if let Err(e) = p.validate("") {
            // the ranges hold (the value was set checked): a relation of the
            // inertias, in 50 bytes
            format!("{id}={v}: {} too large for a rigid body", e.field)
        } else {
            return;
        };
        self.text(MavSeverity::MAV_SEVERITY_WARNING, &warning);
    }

    /// The prefilter's speed limits from the MPC_* parameters.
    pub(super) fn apply_limits(&mut self) {
        let l = &mut self.pf.limits;
        l.v_max_xy = self.params.get("MPC_XY_VEL_MAX");
        l.v_max_up = self.params.get("MPC_Z_VEL_MAX_UP");
        l.v_max_down = self.params.get("MPC_Z_VEL_MAX_DN");
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;

    /// PARAM_SET as a ground station sends it, with the type the parameter
    /// was announced with (`value` as is for a REAL32, its bits for an INT32).
    fn set(v: &mut Vehicle, id: &str, value: f32) -> Option<f32> {
        let kind = v.params.params[v.params.index_of(id).expect("a parameter")].kind;
        set_as(v, id, value, wire_type(kind))
    }

    fn set_as(v: &mut Vehicle, id: &str, value: f32, param_type: MavParamType) -> Option<f32> {
        v.out.clear();
        v.handle(inbound(
            MavMessage::PARAM_SET(PARAM_SET_DATA {
                param_value: value,
                target_system: 1,
                target_component: 1,
                param_id: id.into(),
                param_type,
            }),
            255,
        ));
        sent(v).find_map(|m| match m {
            MavMessage::PARAM_VALUE(p) if p.param_id.to_str() == Ok(id) => Some(p.param_value),
            _ => None,
        })
    }

    /// A ground station's slider at either end sends the bound as a float32:
    /// every parameter takes its own minimum and maximum (14 were refused as
    /// out of their range, the float32 0.12 being below 0.12).
    #[test]
    fn every_parameter_takes_its_own_bounds() {
        let v = vehicle();
        let bounds: Vec<(String, f64, f64)> = v
            .params
            .params
            .iter()
            .filter(|p| p.kind == Kind::Real32 && p.tunable)
            .map(|p| (p.id.clone(), p.min, p.max))
            .collect();
        for (id, lo, hi) in bounds {
            for x in [lo, hi].into_iter().filter(|x| x.abs() < 1e30) {
                let mut v = vehicle();
                set(&mut v, &id, x as f32);
                let refused: Vec<String> = sent(&v)
                    .filter_map(|m| match m {
                        MavMessage::STATUSTEXT(t) => {
                            Some(t.text.to_str().unwrap_or("").to_string())
                        }
                        _ => None,
                    })
                    .filter(|t| t.contains("refused: range"))
                    .collect();
                assert!(refused.is_empty(), "{id} = {x}: {refused:?}");
            }
        }
    }

    #[test]
    fn the_system_id_is_the_command_lines_and_a_write_of_another_is_refused() {
        let mut v = vehicle();
        let int = |x: u32| f32::from_bits(x);
        let echo = set_as(
            &mut v,
            "MAV_SYS_ID",
            int(5),
            MavParamType::MAV_PARAM_TYPE_INT32,
        );
        assert_eq!(echo, Some(int(1)), "the unchanged value is echoed");
        assert_eq!(
            texts(&v),
            ["MAV_SYS_ID=5 refused: set at start (--instance)"]
        );
        // writing back the value it has (a ground station saving every parameter) is fine
        let echo = set_as(
            &mut v,
            "MAV_SYS_ID",
            int(1),
            MavParamType::MAV_PARAM_TYPE_INT32,
        );
        assert_eq!(echo, Some(int(1)));
        assert!(texts(&v).is_empty(), "{:?}", texts(&v));
    }

    #[test]
    fn a_param_set_of_the_other_type_is_refused() {
        let mut v = vehicle();
        let fk = v.params.wire_value(v.params.index_of("RC_FK_X").unwrap());
        // the bytes of INT32 100 are the float 1.4e-43: not taken for a gain
        let int100 = f32::from_bits(100);
        assert_eq!(
            set_as(
                &mut v,
                "RC_FK_X",
                int100,
                MavParamType::MAV_PARAM_TYPE_INT32
            ),
            Some(fk)
        );
        assert_eq!(texts(&v), ["RC_FK_X refused: type INT32, not REAL32"]);
        // nor a float 1.0 for an INT32 (its bits would be 1065353216)
        let before = v
            .params
            .wire_value(v.params.index_of("NAV_DLL_ACT").unwrap());
        assert_eq!(
            set_as(
                &mut v,
                "NAV_DLL_ACT",
                1.0,
                MavParamType::MAV_PARAM_TYPE_REAL32
            ),
            Some(before)
        );
        assert_eq!(count(&v.counters.rejected_values), 2);
    }

    #[test]
    fn param_set_applies_in_range_and_echoes_the_old_value_otherwise() {
        let mut v = vehicle();
        assert_eq!(v.pf.limits.v_max_xy, 3.0); // the default
        assert_eq!(set(&mut v, "MPC_XY_VEL_MAX", 2.0), Some(2.0));
        assert_eq!(v.pf.limits.v_max_xy, 2.0);
        assert_eq!(set(&mut v, "MPC_XY_VEL_MAX", f32::NAN), Some(2.0));
        assert_eq!(set(&mut v, "MPC_XY_VEL_MAX", 1e9), Some(2.0));
        assert_eq!(v.pf.limits.v_max_xy, 2.0);
        assert_eq!(count(&v.counters.rejected_values), 2);
        // a refusal tells the ground station why, as a STATUSTEXT
        assert_eq!(set(&mut v, "RP_MASS", -2.0), Some(0.486));
        let why: Vec<String> = sent(&v)
            .filter_map(|m| match m {
                MavMessage::STATUSTEXT(t) => Some(t.text.to_str().unwrap_or("").to_string()),
                _ => None,
            })
            .collect();
        assert_eq!(why, ["RP_MASS=-2 refused: range [0.001, 1000]"]);
        // a plant its rotors cannot lift is taken, and the ground station warned
        let texts = |v: &Vehicle| -> Vec<(MavSeverity, String)> {
            sent(v)
                .filter_map(|m| match m {
                    MavMessage::STATUSTEXT(t) => {
                        Some((t.severity, t.text.to_str().unwrap_or("").to_string()))
                    }
                    _ => None,
                })
                .collect()
        };
        let (warning, error) = (
            MavSeverity::MAV_SEVERITY_WARNING,
            MavSeverity::MAV_SEVERITY_ERROR,
        );
        let says = |v: &Vehicle, severity, text: &str| {
            assert_eq!(texts(v), [(severity, text.to_string())]);
        };
        assert_eq!(set(&mut v, "RP_MASS", 100.0), Some(100.0));
        says(&v, warning, "RP_MASS=100: cannot hover, 2869>400 rad/s");
        assert_eq!(set(&mut v, "RP_MASS", 0.5), Some(0.5));
        assert!(texts(&v).is_empty(), "a plant that can hover: no warning");
        // a drag within its range but too fast for the RK4 step (kfrx / ixx =
        // 5236 1/s at 1 ms): refused, the plant unchanged
        assert_eq!(set(&mut v, "RP_KFRX", 20.0), Some(5.56e-4));
        says(&v, error, "RP_KFRX=20 refused: too fast for RK4 at 0.001 s");
        assert_eq!(set(&mut v, "RP_KFRX", 1.0), Some(1.0));
        // inertias are set one at a time: a table no rigid body has on the way
        // from one body to another is taken, and the ground station warned
        assert_eq!(set(&mut v, "RP_IZZ", 0.055), Some(0.055));
        says(&v, warning, "RP_IZZ=0.055: izz too large for a rigid body");
        assert_eq!(set(&mut v, "RP_IXX", 0.029), Some(0.029));
        assert_eq!(set(&mut v, "RP_IYY", 0.029), Some(0.029));
        assert!(texts(&v).is_empty(), "the Iris's inertias: no warning");
        // a projection bound is not set past the bound it pairs with
        assert_eq!(set(&mut v, "RC_LAMBDA1_MIN", 50.0), Some(1.0));
        says(&v, error, "RC_LAMBDA1_MIN=50 refused: above lambda1_max");
        // a value far out of range is shown as it was written, in full
        assert_eq!(set(&mut v, "RC_LAMBDA1_MIN", 1e30), Some(1.0));
        says(&v, error, "RC_LAMBDA1_MIN=1e30 refused: range [0, 1000]");
        assert_eq!(set(&mut v, "RC_LAMBDA1_MAX", 60.0), Some(60.0));
        assert_eq!(set(&mut v, "RC_LAMBDA1_MIN", 50.0), Some(50.0));
        // a list request answers every parameter once, with its index
        v.out.clear();
        v.handle(inbound(
            MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
                target_system: 1,
                target_component: 1,
            }),
            255,
        ));
        let idx: Vec<u16> = sent(&v)
            .filter_map(|m| match m {
                MavMessage::PARAM_VALUE(p) => Some(p.param_index),
                _ => None,
            })
            .collect();
        assert_eq!(idx, (0..v.params.params.len() as u16).collect::<Vec<_>>());
    }
}

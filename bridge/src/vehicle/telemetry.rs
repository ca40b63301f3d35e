//! Telemetry: [`Vehicle::build_message`], the one builder of every message
//! the vehicle sends by id (streams and REQUEST_MESSAGE, scheduled in
//! `streams.rs`; the sensor-like ones are in `sensors.rs`), and the link
//! services TIMESYNC and FTP (every FTP request is refused).

use mavlink::dialects::common::*;
use mavlink::MessageData;

use super::{Mode, Vehicle};
use crate::frames;

/// PROTOCOL_VERSION: MAVLink 2 (version 200, from 100 to 200), no spec hashes.
pub(super) fn protocol_version() -> MavMessage {
    MavMessage::PROTOCOL_VERSION(PROTOCOL_VERSION_DATA {
        version: 200,
        min_version: 100,
        max_version: 200,
        spec_version_hash: [0; 8],
        library_version_hash: [0; 8],
    })
}

fn ned_f32(v: [f64; 3]) -> [f32; 3] {
    [v[0] as f32, v[1] as f32, v[2] as f32]
}

/// PWM [µs] PX4 puts out for a stopped (disarmed) motor: PWM_MAIN_DISn default.
const PWM_DISARMED: u16 = 900;

impl Vehicle {
    /// TIMESYNC, PING and FILE_TRANSFER_PROTOCOL (the dispatch sends only these).
    pub(super) fn on_link_service(&mut self, link: usize, from: (u8, u8), msg: MavMessage) {
        match msg {
            MavMessage::FILE_TRANSFER_PROTOCOL(f) => {
                // NAK every request (no FTP server): MAVProxy falls back to the parameter protocol
                let mut payload = [0u8; 251];
                let seq = u16::from_le_bytes([f.payload[0], f.payload[1]]).wrapping_add(1);
                payload[0..2].copy_from_slice(&seq.to_le_bytes());
                payload[2] = f.payload[2];
                payload[3] = 129; // NAK
                payload[4] = 1; // size
                payload[5] = f.payload[3]; // req_opcode
                payload[12] = 4; // kErrUnknownCommand
                self.send(
                    Some(link),
                    MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
                        target_network: 0,
                        target_system: from.0,
                        target_component: from.1,
                        payload,
                    }),
                );
            }
            // a ping request (target 0/0) goes back to its sender, as PX4's
            // MavlinkReceiver::handle_message_ping; answers to ours are dropped
            MavMessage::PING(p) if p.target_system == 0 && p.target_component == 0 => {
                self.send(
                    Some(link),
                    MavMessage::PING(PING_DATA {
                        target_system: from.0,
                        target_component: from.1,
                        ..p
                    }),
                );
            }
            MavMessage::TIMESYNC(ts) if ts.tc1 == 0 => {
                self.send(
                    Some(link),
                    MavMessage::TIMESYNC(TIMESYNC_DATA {
                        tc1: (self.t() * 1e9) as i64,
                        ts1: ts.ts1,
                        target_system: from.0,
                        target_component: from.1,
                    }),
                );
            }
            _ => {}
        }
    }

    pub(super) fn heartbeat(&self) -> MavMessage {
        // the flags of PX4's get_mavlink_navigation_mode: the auto modes and
        // OFFBOARD are AUTO | STABILIZE | GUIDED; ORBIT, a POSCTL sub-mode,
        // has the manual input in place of AUTO
        let mut base = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED
            | MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED;
        base |= match self.mode {
            Mode::Orbit => MavModeFlag::MAV_MODE_FLAG_MANUAL_INPUT_ENABLED,
            _ => MavModeFlag::MAV_MODE_FLAG_AUTO_ENABLED,
        };
        if self.armed {
            base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
        }
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: self.mode.custom_mode(),
            mavtype: MavType::MAV_TYPE_QUADROTOR,
            autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
            base_mode: base,
            system_status: if self.crashed {
                MavState::MAV_STATE_CRITICAL
            } else if self.armed {
                MavState::MAV_STATE_ACTIVE
            } else {
                MavState::MAV_STATE_STANDBY
            },
            mavlink_version: 3,
        })
    }

    pub fn autopilot_version(&self) -> MavMessage {
        use MavProtocolCapability as C;
        let mut custom = [0u8; 8];
        custom.copy_from_slice(b"rotorsim");
        let v = env!("CARGO_PKG_VERSION")
            .split('.')
            .map(|s| s.parse::<u32>().unwrap_or(0))
            .collect::<Vec<_>>();
        let sw = (v[0] << 24) | (v[1] << 16) | (v[2] << 8); // low byte: type 0 = dev
        MavMessage::AUTOPILOT_VERSION(AUTOPILOT_VERSION_DATA {
            capabilities: C::MAV_PROTOCOL_CAPABILITY_MISSION_INT
                | C::MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
                | C::MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
                | C::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
                | C::MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | C::MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
                | C::MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | C::MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
                | C::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED,
            // "rotorsim", plus the instance: each vehicle of a fleet has its own
            uid: 0x726f_746f_7273_696d + (self.cfg.system_id as u64 - 1),
            flight_sw_version: sw,
            middleware_sw_version: sw,
            os_sw_version: 0,
            board_version: 0,
            vendor_id: 0x5253,  // "RS": rotorsim, not a PX4 board vendor
            product_id: 0x0001, // simulated quadrotor
            flight_custom_version: custom,
            middleware_custom_version: custom,
            os_custom_version: [0; 8],
            uid2: [0; 18],
        })
    }

    fn sys_status(&self) -> MavMessage {
        use MavSysStatusSensor as S;
        let sensors = S::MAV_SYS_STATUS_SENSOR_3D_GYRO
            | S::MAV_SYS_STATUS_SENSOR_3D_ACCEL
            | S::MAV_SYS_STATUS_SENSOR_3D_MAG
            | S::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
            | S::MAV_SYS_STATUS_SENSOR_GPS
            | S::MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
            | S::MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
            | S::MAV_SYS_STATUS_SENSOR_YAW_POSITION
            | S::MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
            | S::MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
            | S::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
            | S::MAV_SYS_STATUS_GEOFENCE
            | S::MAV_SYS_STATUS_AHRS
            | S::MAV_SYS_STATUS_SENSOR_BATTERY
            | S::MAV_SYS_STATUS_PREARM_CHECK;
        let mut health = sensors;
        if self.crashed {
            health.remove(S::MAV_SYS_STATUS_PREARM_CHECK);
        }
        let b = &self.battery;
        MavMessage::SYS_STATUS(SYS_STATUS_DATA {
            onboard_control_sensors_present: sensors,
            onboard_control_sensors_enabled: sensors,
            onboard_control_sensors_health: health,
            load: 100,
            voltage_battery: (self.voltage() * 1000.0) as u16,
            current_battery: (b.current_a * 100.0) as i16,
            battery_remaining: (b.soc * 100.0).round() as i8,
            drop_rate_comm: 0,
            errors_comm: 0,
            errors_count1: 0,
            errors_count2: 0,
            errors_count3: 0,
            errors_count4: 0,
            onboard_control_sensors_present_extended: MavSysStatusSensorExtended::empty(),
            onboard_control_sensors_enabled_extended: MavSysStatusSensorExtended::empty(),
            onboard_control_sensors_health_extended: MavSysStatusSensorExtended::empty(),
        })
    }

    fn battery_status(&self) -> MavMessage {
        let mut voltages = [u16::MAX; 10];
        let cells = self.params.get("BAT1_N_CELLS") as usize;
        for v in voltages.iter_mut().take(cells.min(10)) {
            *v = (self.voltage() / cells as f64 * 1000.0) as u16;
        }
        let b = &self.battery;
        MavMessage::BATTERY_STATUS(BATTERY_STATUS_DATA {
            current_consumed: b.consumed_mah as i32,
            energy_consumed: -1,
            temperature: i16::MAX,
            voltages,
            current_battery: (b.current_a * 100.0) as i16,
            id: 0,
            battery_function: MavBatteryFunction::MAV_BATTERY_FUNCTION_ALL,
            mavtype: MavBatteryType::MAV_BATTERY_TYPE_LIPO,
            battery_remaining: (b.soc * 100.0).round() as i8,
            time_remaining: 0,
            charge_state: b.warning.charge_state(),
            voltages_ext: [0; 4],
            mode: MavBatteryMode::MAV_BATTERY_MODE_UNKNOWN,
            fault_bitmask: MavBatteryFault::empty(),
        })
    }

    /// Build a message by id (streams and REQUEST_MESSAGE); None for an id we
    /// do not produce.
    pub fn build_message(&self, id: u32) -> Option<MavMessage> {
        let s = self.cl.plant.state();
        let ned = frames::enu_to_ned([s[0], s[1], s[2]]);
        let vned = frames::enu_to_ned([s[6], s[7], s[8]]);
        let att = frames::euler_enu_to_ned([s[3], s[4], s[5]]);
        let (_, rates) = self.attitude_and_body_rates(); // body FRD, as PX4 sends
        let h = self.cfg.home;
        let (lat, lon, alt) = h.ned_to_global(ned);
        let t = self.t();
        let tb = (t * 1000.0) as u32;
        let heading = att[2].to_degrees().rem_euclid(360.0);
        Some(match id {
            HEARTBEAT_DATA::ID => self.heartbeat(),
            SYS_STATUS_DATA::ID => self.sys_status(),
            EXTENDED_SYS_STATE_DATA::ID => {
                MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA {
                    vtol_state: MavVtolState::MAV_VTOL_STATE_UNDEFINED,
                    landed_state: if !self.flying {
                        MavLandedState::MAV_LANDED_STATE_ON_GROUND
                    } else if self.mode == Mode::Takeoff && s[2] < 0.5 {
                        MavLandedState::MAV_LANDED_STATE_TAKEOFF
                    } else if self.landing() {
                        MavLandedState::MAV_LANDED_STATE_LANDING
                    } else {
                        MavLandedState::MAV_LANDED_STATE_IN_AIR
                    },
                })
            }
            GPS_RAW_INT_DATA::ID => MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA {
                time_usec: (t * 1e6) as u64,
                lat: (lat * 1e7) as i32,
                lon: (lon * 1e7) as i32,
                alt: (alt * 1000.0) as i32,
                eph: 50,
                epv: 80,
                vel: (vned[0].hypot(vned[1]) * 100.0) as u16,
                cog: (vned[1].atan2(vned[0]).to_degrees().rem_euclid(360.0) * 100.0) as u16,
                fix_type: GpsFixType::GPS_FIX_TYPE_3D_FIX,
                satellites_visible: 12,
                alt_ellipsoid: (alt * 1000.0) as i32,
                h_acc: 300,
                v_acc: 500,
                vel_acc: 100,
                hdg_acc: 0,
                yaw: 0,
            }),
            MISSION_CURRENT_DATA::ID => self.mission_current(),
            HOME_POSITION_DATA::ID => self.home_position(),
            GPS_GLOBAL_ORIGIN_DATA::ID => self.gps_global_origin(),
            ORBIT_EXECUTION_STATUS_DATA::ID => return self.orbit_status(),
            BATTERY_STATUS_DATA::ID => self.battery_status(),
            GLOBAL_POSITION_INT_DATA::ID => {
                MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
                    time_boot_ms: tb,
                    lat: (lat * 1e7) as i32,
                    lon: (lon * 1e7) as i32,
                    alt: (alt * 1000.0) as i32,
                    relative_alt: (-ned[2] * 1000.0) as i32,
                    vx: (vned[0] * 100.0) as i16,
                    vy: (vned[1] * 100.0) as i16,
                    vz: (vned[2] * 100.0) as i16,
                    hdg: (heading * 100.0) as u16 % 36000,
                })
            }
            LOCAL_POSITION_NED_DATA::ID => {
                let [x, y, z] = ned_f32(ned);
                let [vx, vy, vz] = ned_f32(vned);
                MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
                    time_boot_ms: tb,
                    x,
                    y,
                    z,
                    vx,
                    vy,
                    vz,
                })
            }
            VFR_HUD_DATA::ID => {
                let p = self.plant_params();
                let w = self.cl.plant.rotor_speeds();
                let thrust: f64 = w.iter().map(|x| p.kp * x * x).sum();
                let tmax = 4.0 * p.kp * p.omega_max * p.omega_max;
                MavMessage::VFR_HUD(VFR_HUD_DATA {
                    airspeed: vned[0].hypot(vned[1]) as f32,
                    groundspeed: vned[0].hypot(vned[1]) as f32,
                    alt: alt as f32,
                    climb: -vned[2] as f32,
                    heading: heading as i16,
                    throttle: (thrust / tmax * 100.0).clamp(0.0, 100.0) as u16,
                })
            }
            ATTITUDE_DATA::ID => MavMessage::ATTITUDE(ATTITUDE_DATA {
                time_boot_ms: tb,
                roll: att[0] as f32,
                pitch: att[1] as f32,
                yaw: att[2] as f32,
                rollspeed: rates[0] as f32,
                pitchspeed: rates[1] as f32,
                yawspeed: rates[2] as f32,
            }),
            ATTITUDE_QUATERNION_DATA::ID => {
                let q = frames::euler_to_quat(att);
                MavMessage::ATTITUDE_QUATERNION(ATTITUDE_QUATERNION_DATA {
                    time_boot_ms: tb,
                    q1: q[0] as f32,
                    q2: q[1] as f32,
                    q3: q[2] as f32,
                    q4: q[3] as f32,
                    rollspeed: rates[0] as f32,
                    pitchspeed: rates[1] as f32,
                    yawspeed: rates[2] as f32,
                    repr_offset_q: [0.0; 4],
                })
            }
            AUTOPILOT_VERSION_DATA::ID => self.autopilot_version(),
            SYSTEM_TIME_DATA::ID => MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA {
                time_unix_usec: self.epoch_us + (t * 1e6) as u64,
                time_boot_ms: tb,
            }),
            // PX4's own time-sync request (tc1 = 0), answered by the client
            TIMESYNC_DATA::ID => MavMessage::TIMESYNC(TIMESYNC_DATA {
                tc1: 0,
                ts1: (t * 1e9) as i64,
                target_system: 0,
                target_component: 0,
            }),
            PING_DATA::ID => MavMessage::PING(PING_DATA {
                time_usec: (t * 1e6) as u64,
                seq: self.ticks as u32,
                target_system: 0,
                target_component: 0,
            }),
            SERVO_OUTPUT_RAW_DATA::ID => {
                let o = self.pwm();
                MavMessage::SERVO_OUTPUT_RAW(SERVO_OUTPUT_RAW_DATA {
                    time_usec: (t * 1e6) as u32,
                    servo1_raw: o[0],
                    servo2_raw: o[1],
                    servo3_raw: o[2],
                    servo4_raw: o[3],
                    ..SERVO_OUTPUT_RAW_DATA::DEFAULT
                })
            }
            ACTUATOR_OUTPUT_STATUS_DATA::ID => {
                let mut actuator = [0.0f32; 32];
                for (a, o) in actuator.iter_mut().zip(self.pwm()) {
                    *a = o as f32;
                }
                MavMessage::ACTUATOR_OUTPUT_STATUS(ACTUATOR_OUTPUT_STATUS_DATA {
                    time_usec: (t * 1e6) as u64,
                    active: 4,
                    actuator,
                })
            }
            ESC_STATUS_DATA::ID => {
                let w = self.cl.plant.rotor_speeds();
                let b = &self.battery;
                MavMessage::ESC_STATUS(ESC_STATUS_DATA {
                    time_usec: (t * 1e6) as u64,
                    rpm: w.map(|x| (x * 60.0 / std::f64::consts::TAU).round() as i32),
                    voltage: [self.voltage() as f32; 4],
                    current: [(b.current_a / 4.0) as f32; 4],
                    index: 0,
                })
            }
            ESC_INFO_DATA::ID => MavMessage::ESC_INFO(ESC_INFO_DATA {
                time_usec: (t * 1e6) as u64,
                error_count: [0; 4],
                counter: self.ticks as u16,
                failure_flags: [0; 4],
                temperature: [i16::MAX; 4], // no thermal model: "not supplied"
                index: 0,
                count: 4,
                connection_type: EscConnectionType::ESC_CONNECTION_TYPE_PPM,
                info: 0b1111, // all four online
            }),
            ATTITUDE_TARGET_DATA::ID if self.flying => {
                let r = frames::euler_enu_to_ned(self.cl.last.attitude_ref);
                // normalised as SET_ATTITUDE_TARGET's thrust (offboard.rs): U1 / (2 m g), 0.5 = hover
                let p = &self.cl.mixer_params;
                let thrust = self.cl.last.mix.wrench[0] / (2.0 * p.mass * p.g);
                MavMessage::ATTITUDE_TARGET(ATTITUDE_TARGET_DATA {
                    time_boot_ms: tb,
                    q: frames::euler_to_quat(r).map(|x| x as f32),
                    body_roll_rate: 0.0,
                    body_pitch_rate: 0.0,
                    body_yaw_rate: 0.0,
                    thrust: thrust.clamp(0.0, 1.0) as f32,
                    // the controllers command the attitude, not body rates
                    type_mask: AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
                        | AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
                        | AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE,
                })
            }
            POSITION_TARGET_LOCAL_NED_DATA::ID if self.flying => {
                let [x, y, z] = ned_f32(frames::enu_to_ned(self.pf.sp.pos));
                let [vx, vy, vz] = ned_f32(frames::enu_to_ned(self.pf.sp.vel));
                let [afx, afy, afz] = ned_f32(frames::enu_to_ned(self.pf.sp.acc));
                MavMessage::POSITION_TARGET_LOCAL_NED(POSITION_TARGET_LOCAL_NED_DATA {
                    time_boot_ms: tb,
                    x,
                    y,
                    z,
                    vx,
                    vy,
                    vz,
                    afx,
                    afy,
                    afz,
                    yaw: frames::yaw_enu_to_ned(self.pf.sp.yaw) as f32,
                    yaw_rate: -self.pf.sp.yaw_rate as f32,
                    type_mask: PositionTargetTypemask::empty(),
                    coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
                })
            }
            POSITION_TARGET_GLOBAL_INT_DATA::ID => {
                // the same reference as POSITION_TARGET_LOCAL_NED, its position global (AMSL)
                let Some(MavMessage::POSITION_TARGET_LOCAL_NED(l)) =
                    self.build_message(POSITION_TARGET_LOCAL_NED_DATA::ID)
                else {
                    return None;
                };
                let (lat, lon, alt) = h.ned_to_global(frames::enu_to_ned(self.pf.sp.pos));
                MavMessage::POSITION_TARGET_GLOBAL_INT(POSITION_TARGET_GLOBAL_INT_DATA {
                    lat_int: (lat * 1e7) as i32,
                    lon_int: (lon * 1e7) as i32,
                    alt: alt as f32,
                    coordinate_frame: MavFrame::MAV_FRAME_GLOBAL_INT,
                    time_boot_ms: l.time_boot_ms,
                    vx: l.vx,
                    vy: l.vy,
                    vz: l.vz,
                    afx: l.afx,
                    afy: l.afy,
                    afz: l.afz,
                    yaw: l.yaw,
                    yaw_rate: l.yaw_rate,
                    type_mask: l.type_mask,
                })
            }
            NAV_CONTROLLER_OUTPUT_DATA::ID if self.flying => {
                // the navigation target is the prefilter's reference
                let r = frames::euler_enu_to_ned(self.cl.last.attitude_ref);
                let tgt = frames::enu_to_ned(self.pf.sp.pos);
                let (dn, de) = (tgt[0] - ned[0], tgt[1] - ned[1]);
                MavMessage::NAV_CONTROLLER_OUTPUT(NAV_CONTROLLER_OUTPUT_DATA {
                    nav_roll: r[0].to_degrees() as f32,
                    nav_pitch: r[1].to_degrees() as f32,
                    alt_error: (ned[2] - tgt[2]) as f32,
                    aspd_error: 0.0,
                    xtrack_error: 0.0,
                    nav_bearing: r[2].to_degrees().round() as i16,
                    target_bearing: de.atan2(dn).to_degrees().round() as i16,
                    wp_dist: dn.hypot(de).round().min(u16::MAX as f64) as u16,
                })
            }
            PROTOCOL_VERSION_DATA::ID => protocol_version(),
            FLIGHT_INFORMATION_DATA::ID => self.flight_information(),
            TIME_ESTIMATE_TO_TARGET_DATA::ID => self.time_estimates(),
            _ => return self.sensor_message(id),
        })
    }

    /// Motor outputs as PX4's PWM [µs]: PWM_MAIN_DISn when disarmed, else
    /// 1000 + 1000 ω/ω_max (linear in rotor speed: the plant has no ESC model).
    fn pwm(&self) -> [u16; 4] {
        let p = self.plant_params();
        let w = self.cl.plant.rotor_speeds();
        if !self.armed {
            return [PWM_DISARMED; 4];
        }
        w.map(|x| (1000.0 + 1000.0 * (x / p.omega_max).clamp(0.0, 1.0)).round() as u16)
    }
}

#[cfg(test)]
mod tests {
    use super::super::streams::all_ids;
    use super::super::test_util::*;
    use super::*;
    use mavlink::Message;

    #[test]
    fn every_message_the_vehicle_streams_is_built_with_its_id() {
        let mut v = vehicle();
        // the set-point messages have data only in the air (as PX4's)
        assert!(v.build_message(ATTITUDE_TARGET_DATA::ID).is_none());
        arm_and_take_off(&mut v);
        run(&mut v, 3.0);
        // ORBIT_EXECUTION_STATUS has data only while orbiting (orbit.rs tests it)
        for id in all_ids()
            .into_iter()
            .filter(|&id| id != ORBIT_EXECUTION_STATUS_DATA::ID)
        {
            let m = v.build_message(id).expect("a streamed id is built");
            assert_eq!(m.message_id(), id, "{}", m.message_name());
        }
        assert!(v.build_message(PARAM_SET_DATA::ID).is_none());
        // climbing steadily: the attitude target is level with about half
        // thrust, the position target is the prefilter's reference in NED
        let Some(MavMessage::ATTITUDE_TARGET(a)) = v.build_message(ATTITUDE_TARGET_DATA::ID) else {
            panic!()
        };
        assert!((a.thrust - 0.5).abs() < 0.05, "hover thrust {}", a.thrust);
        let e = frames::quat_to_euler(a.q.map(f64::from));
        assert!(e[0].abs() < 0.02 && e[1].abs() < 0.02, "{e:?}");
        let Some(MavMessage::POSITION_TARGET_LOCAL_NED(p)) =
            v.build_message(POSITION_TARGET_LOCAL_NED_DATA::ID)
        else {
            panic!()
        };
        // NED: down = -up of the prefilter reference
        assert!(
            (p.z + v.pf.sp.pos[2] as f32).abs() < 1e-4 && p.z < -1.0,
            "{}",
            p.z
        );
    }

    /// HEARTBEAT's base mode carries PX4's flags for each mode, and its custom
    /// mode PX4's main and sub mode.
    #[test]
    fn the_heartbeat_says_each_mode_as_px4_does() {
        use MavModeFlag as F;
        let mut v = vehicle();
        let common = F::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            | F::MAV_MODE_FLAG_STABILIZE_ENABLED
            | F::MAV_MODE_FLAG_GUIDED_ENABLED;
        let modes = [
            (Mode::Takeoff, F::MAV_MODE_FLAG_AUTO_ENABLED, (4, 2)),
            (Mode::Hold, F::MAV_MODE_FLAG_AUTO_ENABLED, (4, 3)),
            (Mode::Mission, F::MAV_MODE_FLAG_AUTO_ENABLED, (4, 4)),
            (Mode::Rtl, F::MAV_MODE_FLAG_AUTO_ENABLED, (4, 5)),
            (Mode::Land, F::MAV_MODE_FLAG_AUTO_ENABLED, (4, 6)),
            (Mode::Offboard, F::MAV_MODE_FLAG_AUTO_ENABLED, (6, 0)),
            (Mode::Orbit, F::MAV_MODE_FLAG_MANUAL_INPUT_ENABLED, (3, 1)),
        ];
        for (mode, flag, (main, sub)) in modes {
            v.mode = mode;
            let MavMessage::HEARTBEAT(h) = v.heartbeat() else {
                panic!()
            };
            assert_eq!(h.base_mode, common | flag, "{mode:?}");
            assert_eq!(h.custom_mode, (main << 16) | (sub << 24), "{mode:?}");
        }
        arm_and_take_off(&mut v);
        let MavMessage::HEARTBEAT(h) = v.heartbeat() else {
            panic!()
        };
        assert!(h.base_mode.contains(F::MAV_MODE_FLAG_SAFETY_ARMED));
    }

    #[test]
    fn a_ping_request_is_returned_to_its_sender() {
        let mut v = vehicle();
        v.out.clear();
        let ping = PING_DATA {
            time_usec: 42,
            seq: 7,
            target_system: 0,
            target_component: 0,
        };
        v.handle(inbound(MavMessage::PING(ping.clone()), 255));
        let back = sent(&v).find_map(|m| match m {
            MavMessage::PING(p) => Some(p.clone()),
            _ => None,
        });
        let want = PING_DATA {
            target_system: 255,
            target_component: 190,
            ..ping
        };
        assert_eq!(back, Some(want));
        assert_eq!(v.out[0].link, Some(1));
    }

    #[test]
    fn system_time_is_the_epoch_plus_simulated_time() {
        let mut v = vehicle();
        v.epoch_us = 1_700_000_000_000_000;
        run(&mut v, 1.0);
        let Some(MavMessage::SYSTEM_TIME(st)) = v.build_message(SYSTEM_TIME_DATA::ID) else {
            panic!()
        };
        assert_eq!(st.time_unix_usec, 1_700_000_001_000_000);
        assert_eq!(st.time_boot_ms, 1000);
    }
}

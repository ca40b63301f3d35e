//! Sensor-like messages derived from the simulated true state, in PX4's
//! frames and units: HIGHRES_IMU, SCALED_IMU, SCALED_PRESSURE, ODOMETRY,
//! ALTITUDE, DISTANCE_SENSOR, HIL_STATE_QUATERNION, VIBRATION, WIND_COV and
//! ESTIMATOR_STATUS.
//!
//! No noise, bias or delay: every value is the true state.
//! - Accelerometer: specific force in body FRD, `R^T (a - g)`, with `a` the
//!   plant's acceleration (`Plant::acceleration`: for the native plant its
//!   right-hand side, seed 000 eq. 1) and 0 on the ground; `g` = (0, 0, g) NED. At rest or in hover it reads -g on z.
//! - Gyroscope: body FRD rates from the Euler-angle rates
//!   ([`frames::euler_rates_to_body`]).
//! - Magnetometer: a fixed earth field [`EARTH_FIELD_NED`] rotated into the body.
//! - Barometer: the ISA troposphere at the AMSL altitude ([`isa`]).
//! - Range finder: one downward-facing laser on flat ground at z = 0.

use mavlink::dialects::common::*;
use mavlink::MessageData;
use rotorsim_model::Plant;

use super::Vehicle;
use crate::frames;

/// The fixed earth magnetic field [gauss] in NED: a constant, not a field model
/// (about the WMM field of central Europe, where the default home is).
pub const EARTH_FIELD_NED: [f64; 3] = [0.21, 0.015, 0.43];

/// Range finder limits [m].
pub const RANGE_MIN: f64 = 0.1;
pub const RANGE_MAX: f64 = 40.0;

/// ISA troposphere: pressure [Pa] and temperature [K] at altitude `h` AMSL [m]
/// (T = 288.15 - 0.0065 h, p = 101325 (T/288.15)^5.25588).
pub fn isa(h: f64) -> (f64, f64) {
    let t = 288.15 - 0.0065 * h;
    (101_325.0 * (t / 288.15).powf(5.255_88), t)
}

/// True-state IMU in body FRD.
#[derive(Clone, Copy, Debug)]
pub struct Imu {
    /// Specific force [m/s²].
    pub acc: [f64; 3],
    /// Angular rate [rad/s].
    pub gyro: [f64; 3],
    /// Magnetic field [gauss].
    pub mag: [f64; 3],
}

fn f32s(v: [f64; 3]) -> [f32; 3] {
    v.map(|x| x as f32)
}

/// NED Euler angles (roll, pitch, yaw) and body FRD rates of a plant state.
pub fn attitude_and_body_rates(s: &[f64; 12]) -> ([f64; 3], [f64; 3]) {
    let att = frames::euler_enu_to_ned([s[3], s[4], s[5]]);
    let rates = frames::rates_enu_to_ned([s[9], s[10], s[11]]);
    (att, frames::euler_rates_to_body(att, rates))
}

/// Acceleration of the plant in NED [m/s²] under the rotor-speed command
/// `omega_cmd` ([`Plant::acceleration`]: 0 resting on the ground).
pub fn acceleration_ned<P: Plant + ?Sized>(p: &P, omega_cmd: &[f64; 4]) -> [f64; 3] {
    frames::enu_to_ned(p.acceleration(omega_cmd))
}

/// The true IMU of a plant (body FRD) under `omega_cmd`, with gravity `g`
/// [m/s²] and the earth magnetic field `field_ned` [gauss].
pub fn true_imu<P: Plant + ?Sized>(
    p: &P,
    omega_cmd: &[f64; 4],
    g: f64,
    field_ned: [f64; 3],
) -> Imu {
    let (att, gyro) = attitude_and_body_rates(&p.state());
    let a = acceleration_ned(p, omega_cmd);
    Imu {
        acc: frames::ned_to_body(att, [a[0], a[1], a[2] - g]),
        gyro,
        mag: frames::ned_to_body(att, field_ned),
    }
}

impl Vehicle {
    /// NED Euler angles (roll, pitch, yaw) and body FRD rates of the plant.
    pub(super) fn attitude_and_body_rates(&self) -> ([f64; 3], [f64; 3]) {
        attitude_and_body_rates(&self.cl.plant.state())
    }

    pub(super) fn imu(&self) -> Imu {
        true_imu(
            &self.cl.plant,
            &self.cl.last.mix.omega,
            self.plant_params().g,
            EARTH_FIELD_NED,
        )
    }

    /// Altitude AMSL [m].
    fn amsl(&self) -> f64 {
        self.cfg.home.alt_m + self.cl.plant.state()[2]
    }

    /// Slant range of the downward range finder [m] (None beyond its range).
    fn range(&self) -> Option<f64> {
        let s = self.cl.plant.state();
        let tilt = s[3].cos() * s[4].cos();
        let d = s[2].max(0.0) / tilt.max(1e-3);
        (tilt > 0.0 && (RANGE_MIN..=RANGE_MAX).contains(&d)).then_some(d)
    }

    pub(super) fn sensor_message(&self, id: u32) -> Option<MavMessage> {
        let t = self.t();
        let tus = (t * 1e6) as u64;
        let tb = (t * 1000.0) as u32;
        let s = self.cl.plant.state();
        Some(match id {
            HIGHRES_IMU_DATA::ID => {
                let m = self.imu();
                let (p, temp) = isa(self.amsl());
                let [xacc, yacc, zacc] = f32s(m.acc);
                let [xgyro, ygyro, zgyro] = f32s(m.gyro);
                let [xmag, ymag, zmag] = f32s(m.mag);
                MavMessage::HIGHRES_IMU(HIGHRES_IMU_DATA {
                    time_usec: tus,
                    xacc,
                    yacc,
                    zacc,
                    xgyro,
                    ygyro,
                    zgyro,
                    xmag,
                    ymag,
                    zmag,
                    abs_pressure: (p / 100.0) as f32,
                    diff_pressure: 0.0,
                    pressure_alt: self.amsl() as f32,
                    temperature: (temp - 273.15) as f32,
                    // every field but the differential pressure (no airspeed sensor)
                    fields_updated: HighresImuUpdatedFlags::from_bits_truncate(0x1bff),
                    id: 0,
                })
            }
            SCALED_IMU_DATA::ID => {
                let m = self.imu();
                let g = self.plant_params().g;
                let mg = |v: f64| (v / g * 1000.0).round() as i16;
                let milli = |v: f64| (v * 1000.0).round() as i16;
                let (_, temp) = isa(self.amsl());
                MavMessage::SCALED_IMU(SCALED_IMU_DATA {
                    time_boot_ms: tb,
                    xacc: mg(m.acc[0]),
                    yacc: mg(m.acc[1]),
                    zacc: mg(m.acc[2]),
                    xgyro: milli(m.gyro[0]),
                    ygyro: milli(m.gyro[1]),
                    zgyro: milli(m.gyro[2]),
                    xmag: milli(m.mag[0]),
                    ymag: milli(m.mag[1]),
                    zmag: milli(m.mag[2]),
                    temperature: ((temp - 273.15) * 100.0).round() as i16,
                })
            }
            SCALED_PRESSURE_DATA::ID => {
                let (p, temp) = isa(self.amsl());
                MavMessage::SCALED_PRESSURE(SCALED_PRESSURE_DATA {
                    time_boot_ms: tb,
                    press_abs: (p / 100.0) as f32,
                    press_diff: 0.0,
                    temperature: ((temp - 273.15) * 100.0).round() as i16,
                    temperature_press_diff: 0,
                })
            }
            ODOMETRY_DATA::ID => {
                let (att, w) = self.attitude_and_body_rates();
                let pos = frames::enu_to_ned([s[0], s[1], s[2]]);
                let v = frames::ned_to_body(att, frames::enu_to_ned([s[6], s[7], s[8]]));
                let q = frames::euler_to_quat(att).map(|x| x as f32);
                let [x, y, z] = f32s(pos);
                let [vx, vy, vz] = f32s(v);
                let [rollspeed, pitchspeed, yawspeed] = f32s(w);
                let mut unknown = [0.0f32; 21];
                unknown[0] = f32::NAN; // covariance unknown (MAVLink: NaN first element)
                MavMessage::ODOMETRY(ODOMETRY_DATA {
                    time_usec: tus,
                    x,
                    y,
                    z,
                    q,
                    vx,
                    vy,
                    vz,
                    rollspeed,
                    pitchspeed,
                    yawspeed,
                    pose_covariance: unknown,
                    velocity_covariance: unknown,
                    frame_id: MavFrame::MAV_FRAME_LOCAL_NED,
                    child_frame_id: MavFrame::MAV_FRAME_BODY_FRD,
                    reset_counter: 0,
                    estimator_type: MavEstimatorType::MAV_ESTIMATOR_TYPE_AUTOPILOT,
                    quality: 100,
                })
            }
            ALTITUDE_DATA::ID => {
                let amsl = self.amsl() as f32;
                let range = self.range();
                MavMessage::ALTITUDE(ALTITUDE_DATA {
                    time_usec: tus,
                    altitude_monotonic: amsl,
                    altitude_amsl: amsl,
                    altitude_local: s[2] as f32,
                    altitude_relative: (s[2] - self.nav.home[2]) as f32, // above home
                    altitude_terrain: if range.is_some() {
                        self.cfg.home.alt_m as f32
                    } else {
                        f32::NAN
                    },
                    bottom_clearance: range.map_or(f32::NAN, |_| s[2] as f32),
                })
            }
            DISTANCE_SENSOR_DATA::ID => {
                let cm = |m: f64| (m * 100.0).round() as u16;
                let (d, quality) = match self.range() {
                    Some(d) => (cm(d), 100),
                    None => (cm(RANGE_MAX) + 1, 0), // out of range: above max_distance
                };
                MavMessage::DISTANCE_SENSOR(DISTANCE_SENSOR_DATA {
                    time_boot_ms: tb,
                    min_distance: cm(RANGE_MIN),
                    max_distance: cm(RANGE_MAX),
                    current_distance: d,
                    mavtype: MavDistanceSensor::MAV_DISTANCE_SENSOR_LASER,
                    id: 0,
                    orientation: MavSensorOrientation::MAV_SENSOR_ROTATION_PITCH_270,
                    covariance: 0,
                    horizontal_fov: 0.0,
                    vertical_fov: 0.0,
                    quaternion: [0.0; 4],
                    signal_quality: quality,
                })
            }
            HIL_STATE_QUATERNION_DATA::ID => {
                let (att, w) = self.attitude_and_body_rates();
                let ned = frames::enu_to_ned([s[0], s[1], s[2]]);
                let v = frames::enu_to_ned([s[6], s[7], s[8]]);
                let (lat, lon, alt) = self.cfg.home.ned_to_global(ned);
                let m = self.imu();
                let g = self.plant_params().g;
                let mg = |a: f64| (a / g * 1000.0).round() as i16;
                let speed = (v[0].hypot(v[1]) * 100.0) as u16;
                MavMessage::HIL_STATE_QUATERNION(HIL_STATE_QUATERNION_DATA {
                    time_usec: tus,
                    attitude_quaternion: frames::euler_to_quat(att).map(|x| x as f32),
                    rollspeed: w[0] as f32,
                    pitchspeed: w[1] as f32,
                    yawspeed: w[2] as f32,
                    lat: (lat * 1e7) as i32,
                    lon: (lon * 1e7) as i32,
                    alt: (alt * 1000.0) as i32,
                    vx: (v[0] * 100.0) as i16,
                    vy: (v[1] * 100.0) as i16,
                    vz: (v[2] * 100.0) as i16,
                    ind_airspeed: speed, // no wind: airspeed = ground speed
                    true_airspeed: speed,
                    xacc: mg(m.acc[0]),
                    yacc: mg(m.acc[1]),
                    zacc: mg(m.acc[2]),
                })
            }
            // no vibration and no clipping: the true state is smooth
            VIBRATION_DATA::ID => MavMessage::VIBRATION(VIBRATION_DATA {
                time_usec: tus,
                ..VIBRATION_DATA::DEFAULT
            }),
            // the bridge flies without wind (its disturbance input is zero)
            WIND_COV_DATA::ID => MavMessage::WIND_COV(WIND_COV_DATA {
                time_usec: tus,
                wind_x: 0.0,
                wind_y: 0.0,
                wind_z: 0.0,
                var_horiz: 0.0,
                var_vert: 0.0,
                wind_alt: self.amsl() as f32,
                horiz_accuracy: 0.0,
                vert_accuracy: 0.0,
            }),
            ESTIMATOR_STATUS_DATA::ID => {
                use EstimatorStatusFlags as F;
                let mut flags = F::ESTIMATOR_ATTITUDE
                    | F::ESTIMATOR_VELOCITY_HORIZ
                    | F::ESTIMATOR_VELOCITY_VERT
                    | F::ESTIMATOR_POS_HORIZ_REL
                    | F::ESTIMATOR_POS_HORIZ_ABS
                    | F::ESTIMATOR_POS_VERT_ABS
                    | F::ESTIMATOR_PRED_POS_HORIZ_REL
                    | F::ESTIMATOR_PRED_POS_HORIZ_ABS;
                if self.range().is_some() {
                    flags |= F::ESTIMATOR_POS_VERT_AGL;
                }
                // the "estimate" is the true state: every test ratio 0
                MavMessage::ESTIMATOR_STATUS(ESTIMATOR_STATUS_DATA {
                    time_usec: tus,
                    flags,
                    ..ESTIMATOR_STATUS_DATA::DEFAULT
                })
            }
            _ => return None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;

    #[test]
    fn imu_reads_minus_g_and_no_rotation_in_hover_and_on_the_ground() {
        let mut v = vehicle();
        run(&mut v, 0.5);
        let g = v.plant_params().g;
        let m = v.imu();
        assert!(
            (m.acc[2] + g).abs() < 1e-6 && m.acc[0].abs() < 1e-6,
            "{:?}",
            m.acc
        );
        arm_and_take_off(&mut v);
        run(&mut v, 15.0);
        assert!(v.flying && v.cl.plant.state()[2] > 2.0);
        let m = v.imu();
        assert!((m.acc[2] + g).abs() < 0.05, "hover accel {:?}", m.acc);
        assert!(
            m.acc[0].abs() < 0.05 && m.acc[1].abs() < 0.05,
            "{:?}",
            m.acc
        );
        assert!(m.gyro.iter().all(|w| w.abs() < 0.01), "gyro {:?}", m.gyro);
        // level: the magnetometer reads the earth field rotated by the yaw only
        let (att, _) = v.attitude_and_body_rates();
        let b = frames::ned_to_body([0.0, 0.0, att[2]], EARTH_FIELD_NED);
        assert!((0..3).all(|i| (m.mag[i] - b[i]).abs() < 0.01));
    }

    #[test]
    fn barometer_reads_the_isa_pressure_at_home() {
        let v = vehicle();
        let h = v.cfg.home.alt_m;
        let Some(MavMessage::SCALED_PRESSURE(p)) = v.sensor_message(SCALED_PRESSURE_DATA::ID)
        else {
            panic!()
        };
        // 488 m AMSL: 955.98 hPa, 11.83 degC in the ISA
        assert!((h - 488.0).abs() < 1e-9);
        assert!((p.press_abs - 955.98).abs() < 0.01, "{}", p.press_abs);
        assert_eq!(p.temperature, 1183);
        assert!((isa(0.0).0 - 101_325.0).abs() < 1e-6);
        assert!((isa(11_000.0).0 - 22_632.0).abs() < 2.0); // tropopause
    }

    #[test]
    fn odometry_is_local_ned_with_body_velocity() {
        let mut v = vehicle();
        // plant state: 1 m/s East, facing East (internal yaw 0) = 1 m/s forward
        let mut x = [0.0; 12];
        x[6] = 1.0;
        x[2] = 3.0;
        v.cl.plant.reset(&x).unwrap();
        let Some(MavMessage::ODOMETRY(o)) = v.sensor_message(ODOMETRY_DATA::ID) else {
            panic!()
        };
        assert_eq!(
            (o.frame_id, o.child_frame_id),
            (MavFrame::MAV_FRAME_LOCAL_NED, MavFrame::MAV_FRAME_BODY_FRD)
        );
        assert!((o.vx - 1.0).abs() < 1e-6 && o.vy.abs() < 1e-6 && o.vz.abs() < 1e-6);
        assert!((o.z + 3.0).abs() < 1e-6);
        let Some(MavMessage::DISTANCE_SENSOR(d)) = v.sensor_message(DISTANCE_SENSOR_DATA::ID)
        else {
            panic!()
        };
        assert_eq!(d.current_distance, 300);
    }
}

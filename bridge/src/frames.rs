//! The one place where the internal frame meets MAVLink's NED frame.
//!
//! Internal (model crate): earth frame **ENU** — x = East, y = North, z = Up —
//! with a body frame FLU (forward, left, up) and ZYX Euler angles (phi, theta,
//! psi), psi measured counter-clockwise from East. This is the right-handed
//! z-up frame of the plant.
//!
//! MAVLink: earth frame **NED** (x = North, y = East, z = Down), body FRD,
//! yaw clockwise from North.
//!
//! | quantity   | NED from ENU                 |
//! |------------|------------------------------|
//! | position   | (n, e, d) = (y, x, -z)       |
//! | roll       | phi                          |
//! | pitch      | -theta                       |
//! | yaw        | pi/2 - psi (wrapped)         |
//! | roll rate  | phi_dot                      |
//! | pitch rate | -theta_dot                   |
//! | yaw rate   | -psi_dot                     |
//!
//! Those are Euler-angle rates; body FRD rates (p, q, r) follow from the NED
//! angles and rates by the ZYX kinematics ([`euler_rates_to_body`]).
//!
//! Global positions use a flat-earth tangent plane at the configurable home.

use rotorsim_model::controller::wrap_angle;
use rotorsim_model::params::out_of_range;
use std::f64::consts::FRAC_PI_2;

/// Mean earth radius used for the tangent-plane conversion [m].
pub const EARTH_RADIUS: f64 = 6_371_000.0;

/// ENU vector → NED vector (also for velocities and accelerations).
#[inline]
pub fn enu_to_ned(v: [f64; 3]) -> [f64; 3] {
    [v[1], v[0], -v[2]]
}

/// NED vector → ENU vector.
#[inline]
pub fn ned_to_enu(v: [f64; 3]) -> [f64; 3] {
    [v[1], v[0], -v[2]]
}

/// Internal yaw (CCW from East) → NED yaw (CW from North), wrapped to (-pi, pi].
#[inline]
pub fn yaw_enu_to_ned(psi: f64) -> f64 {
    wrap_angle(FRAC_PI_2 - psi)
}

/// NED yaw → internal yaw (the map is its own inverse).
#[inline]
pub fn yaw_ned_to_enu(yaw: f64) -> f64 {
    wrap_angle(FRAC_PI_2 - yaw)
}

/// Internal Euler angles (phi, theta, psi) → NED (roll, pitch, yaw).
#[inline]
pub fn euler_enu_to_ned(a: [f64; 3]) -> [f64; 3] {
    [a[0], -a[1], yaw_enu_to_ned(a[2])]
}

/// NED (roll, pitch, yaw) → internal Euler angles.
#[inline]
pub fn euler_ned_to_enu(a: [f64; 3]) -> [f64; 3] {
    [a[0], -a[1], yaw_ned_to_enu(a[2])]
}

/// Internal Euler rates → NED Euler rates (and back: the map is an involution).
#[inline]
pub fn rates_enu_to_ned(r: [f64; 3]) -> [f64; 3] {
    [r[0], -r[1], -r[2]]
}

/// Body FRD torque (or any body vector) → the plant's body FLU: x kept, y and z negated.
#[inline]
pub fn frd_to_flu(v: [f64; 3]) -> [f64; 3] {
    [v[0], -v[1], -v[2]]
}

/// Rotation matrix body FRD -> local NED of NED ZYX Euler angles (roll, pitch,
/// yaw): `v_ned = R v_frd`.
pub fn rot_body_to_ned(a: [f64; 3]) -> [[f64; 3]; 3] {
    let (sr, cr) = a[0].sin_cos();
    let (sp, cp) = a[1].sin_cos();
    let (sy, cy) = a[2].sin_cos();
    [
        [cp * cy, sr * sp * cy - cr * sy, cr * sp * cy + sr * sy],
        [cp * sy, sr * sp * sy + cr * cy, cr * sp * sy - sr * cy],
        [-sp, sr * cp, cr * cp],
    ]
}

/// Local NED vector -> body FRD (`R^T v`) at NED Euler angles `a`.
pub fn ned_to_body(a: [f64; 3], v: [f64; 3]) -> [f64; 3] {
    let r = rot_body_to_ned(a);
    [0, 1, 2].map(|j| r[0][j] * v[0] + r[1][j] * v[1] + r[2][j] * v[2])
}

/// NED ZYX Euler angles and their rates -> body FRD angular rates (p, q, r),
/// the kinematic relation of ZYX angles: p = roll' - yaw' sin(pitch),
/// q = pitch' cos(roll) + yaw' sin(roll) cos(pitch),
/// r = -pitch' sin(roll) + yaw' cos(roll) cos(pitch).
/// The plant's state holds Euler-angle rates (docs/model.md#quadrotor-plant);
/// convert them with [`rates_enu_to_ned`] first.
pub fn euler_rates_to_body(a: [f64; 3], rates: [f64; 3]) -> [f64; 3] {
    let (sr, cr) = a[0].sin_cos();
    let (sp, cp) = a[1].sin_cos();
    let [dr, dp, dy] = rates;
    [
        dr - dy * sp,
        dp * cr + dy * sr * cp,
        -dp * sr + dy * cr * cp,
    ]
}

/// Rotate a body-NED (forward, right, down) vector by a NED yaw into local NED.
#[inline]
pub fn body_ned_to_local_ned(v: [f64; 3], yaw_ned: f64) -> [f64; 3] {
    let (s, c) = yaw_ned.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]
}

/// NED Euler angles (ZYX) → quaternion [w, x, y, z] (MAVLink order).
pub fn euler_to_quat(a: [f64; 3]) -> [f64; 4] {
    let (sr, cr) = (a[0] / 2.0).sin_cos();
    let (sp, cp) = (a[1] / 2.0).sin_cos();
    let (sy, cy) = (a[2] / 2.0).sin_cos();
    [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]
}

/// Quaternion [w, x, y, z] → ZYX Euler angles (roll, pitch, yaw).
pub fn quat_to_euler(q: [f64; 4]) -> [f64; 3] {
    let [w, x, y, z] = q;
    let n = (w * w + x * x + y * y + z * z).sqrt();
    let (w, x, y, z) = (w / n, x / n, y / n, z / n);
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    [roll, pitch, yaw]
}

/// Home of the local frame: latitude, longitude [deg], altitude AMSL [m].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Home {
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub alt_m: f64,
}

impl Home {
    /// Latitudes a home may have [deg]. East maps to longitude through
    /// 1/cos(lat), so the poles themselves are left out.
    pub const LAT_RANGE: (f64, f64) = (-89.0, 89.0);
    /// Longitudes [deg].
    pub const LON_RANGE: (f64, f64) = (-180.0, 180.0);
    /// Altitudes AMSL [m]: the barometer's ISA troposphere
    /// ([`crate::vehicle::sensors::isa`]) with room to climb; past 44 km its
    /// temperature goes below zero and the pressure is NaN.
    pub const ALT_RANGE: (f64, f64) = (-1e3, 1e4);

    /// A home within the ranges above; the error names the part that is not.
    pub fn new(lat_deg: f64, lon_deg: f64, alt_m: f64) -> Result<Home, String> {
        for (what, v, range, unit) in [
            ("latitude", lat_deg, Self::LAT_RANGE, "deg"),
            ("longitude", lon_deg, Self::LON_RANGE, "deg"),
            ("altitude", alt_m, Self::ALT_RANGE, "m AMSL"),
        ] {
            if let Some(e) = out_of_range(v, range, unit) {
                return Err(format!("{what} {e}"));
            }
        }
        Ok(Home {
            lat_deg,
            lon_deg,
            alt_m,
        })
    }

    /// Local NED (north, east, down) [m] → (lat deg, lon deg, alt AMSL m).
    pub fn ned_to_global(&self, ned: [f64; 3]) -> (f64, f64, f64) {
        let lat = self.lat_deg + (ned[0] / EARTH_RADIUS).to_degrees();
        let lon =
            self.lon_deg + (ned[1] / (EARTH_RADIUS * self.lat_deg.to_radians().cos())).to_degrees();
        (lat, lon, self.alt_m - ned[2])
    }

    /// (lat deg, lon deg, alt AMSL m) → local NED [m].
    pub fn global_to_ned(&self, lat: f64, lon: f64, alt: f64) -> [f64; 3] {
        let n = (lat - self.lat_deg).to_radians() * EARTH_RADIUS;
        let e = (lon - self.lon_deg).to_radians() * EARTH_RADIUS * self.lat_deg.to_radians().cos();
        [n, e, self.alt_m - alt]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One declaration of where a home may be, for `--home` and
    /// SET_GPS_GLOBAL_ORIGIN alike; the refusal names the part.
    #[test]
    fn home_ranges() {
        let h = Home::new(47.397742, 8.545594, 488.0).unwrap();
        assert_eq!(h.ned_to_global([0.0; 3]), (47.397742, 8.545594, 488.0));
        assert_eq!(
            Home::new(90.0, 0.0, 0.0).unwrap_err(),
            "latitude 90 is out of range [-89, 89] deg"
        );
        assert!(Home::new(0.0, 180.5, 0.0)
            .unwrap_err()
            .starts_with("longitude 180.5"));
        assert!(Home::new(0.0, 0.0, 1e300)
            .unwrap_err()
            .starts_with("altitude 1e300"));
        assert!(Home::new(f64::NAN, 0.0, 0.0)
            .unwrap_err()
            .starts_with("latitude NaN"));
        // the barometer is defined over the whole altitude range
        for alt in [Home::ALT_RANGE.0, Home::ALT_RANGE.1] {
            let (p, t) = crate::vehicle::sensors::isa(alt);
            assert!(p.is_finite() && p > 0.0 && t > 0.0, "{alt}: {p} Pa, {t} K");
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn position_round_trip_and_axes() {
        // 1 m East, 2 m North, 3 m up
        let ned = enu_to_ned([1.0, 2.0, 3.0]);
        assert_eq!(ned, [2.0, 1.0, -3.0]);
        assert_eq!(ned_to_enu(ned), [1.0, 2.0, 3.0]);
    }

    #[test]
    fn yaw_convention() {
        // internal psi = 0 faces East = NED yaw +90 deg
        assert!(close(yaw_enu_to_ned(0.0), FRAC_PI_2));
        // facing North
        assert!(close(yaw_enu_to_ned(FRAC_PI_2), 0.0));
        for psi in [-3.0, -1.0, 0.0, 0.5, 2.5] {
            assert!(close(yaw_ned_to_enu(yaw_enu_to_ned(psi)), psi));
        }
    }

    #[test]
    fn euler_round_trip() {
        let a = [0.1, -0.2, 0.7];
        let b = euler_ned_to_enu(euler_enu_to_ned(a));
        for i in 0..3 {
            assert!(close(a[i], b[i]));
        }
    }

    #[test]
    fn pitch_sign_matches_thrust_direction() {
        // internal theta > 0 tilts thrust towards +x (East) = forward when facing East;
        // in NED/FRD forward acceleration means nose down, i.e. negative pitch.
        let ned = euler_enu_to_ned([0.0, 0.2, 0.0]);
        assert!(ned[1] < 0.0);
    }

    #[test]
    fn quaternion_round_trip() {
        let a = [0.3, -0.4, 1.2];
        let b = quat_to_euler(euler_to_quat(a));
        for i in 0..3 {
            assert!((a[i] - b[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn body_frame_rotation() {
        // facing East (yaw 90 deg), 1 m/s forward is 1 m/s East
        let v = body_ned_to_local_ned([1.0, 0.0, 0.0], FRAC_PI_2);
        assert!(close(v[0], 0.0) && close(v[1], 1.0));
    }

    #[test]
    fn body_rates_match_the_rotation_derivative() {
        // skew(w) = R^T dR/dt, dR/dt by central differences along the Euler rates
        let a = [0.3, -0.2, 1.1];
        let da = [0.4, -0.7, 0.9];
        let h = 1e-6;
        let step = |s: f64| [0, 1, 2].map(|i| a[i] + s * h * da[i]);
        let (rp, rm, r) = (
            rot_body_to_ned(step(1.0)),
            rot_body_to_ned(step(-1.0)),
            rot_body_to_ned(a),
        );
        let mut w = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                w[i][j] = (0..3)
                    .map(|k| r[k][i] * (rp[k][j] - rm[k][j]) / (2.0 * h))
                    .sum();
            }
        }
        let b = euler_rates_to_body(a, da);
        let from_skew = [w[2][1], w[0][2], w[1][0]];
        for i in 0..3 {
            assert!((b[i] - from_skew[i]).abs() < 1e-6, "{b:?} {from_skew:?}");
        }
        // level: body rates are the Euler rates
        assert_eq!(
            euler_rates_to_body([0.0, 0.0, 2.0], [0.1, 0.2, 0.3]),
            [0.1, 0.2, 0.3]
        );
    }

    #[test]
    fn rotation_agrees_with_the_quaternion_and_gravity_reads_minus_g() {
        let a = [0.2, 0.1, -0.5];
        let q = euler_to_quat(a);
        let r = rot_body_to_ned(a);
        let [w, x, y, z] = q;
        // first column of the quaternion's rotation matrix
        let c0 = [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y + w * z),
            2.0 * (x * z - w * y),
        ];
        for i in 0..3 {
            assert!((r[i][0] - c0[i]).abs() < 1e-12);
        }
        // level at rest, specific force R^T(a - g) with a = 0 is -g on body z
        let f = ned_to_body([0.0, 0.0, 0.7], [0.0, 0.0, -9.81]);
        assert!(f[0].abs() < 1e-12 && f[1].abs() < 1e-12 && (f[2] + 9.81).abs() < 1e-12);
        // nose up 90 deg: gravity along body x
        let f = ned_to_body([0.0, FRAC_PI_2, 0.0], [0.0, 0.0, 1.0]);
        assert!((f[0] + 1.0).abs() < 1e-12);
    }

    #[test]
    fn global_round_trip() {
        let h = Home {
            lat_deg: 47.397742,
            lon_deg: 8.545594,
            alt_m: 488.0,
        };
        let (lat, lon, alt) = h.ned_to_global([10.0, -5.0, -2.0]);
        let ned = h.global_to_ned(lat, lon, alt);
        assert!((ned[0] - 10.0).abs() < 1e-6 && (ned[1] + 5.0).abs() < 1e-6);
        assert!((ned[2] + 2.0).abs() < 1e-9 && close(alt, 490.0));
    }
}

/// Per-axis NED items (north, east, down) → ENU items (east, north, up), with
/// `neg` negating an item (down → up). Used for per-axis set-point targets.
pub fn ned_axes_to_enu<T: Copy>(a: [T; 3], neg: impl Fn(T) -> T) -> [T; 3] {
    [a[1], a[0], neg(a[2])]
}

#[cfg(test)]
mod axis_tests {
    #[test]
    fn per_axis_mapping_matches_vector_mapping() {
        let v = [1.0, 2.0, 3.0];
        assert_eq!(super::ned_axes_to_enu(v, |x: f64| -x), super::ned_to_enu(v));
    }
}

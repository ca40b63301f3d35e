//! Sensor errors on top of the bridge's true IMU
//! ([`rotorsim_bridge::vehicle::sensors::true_imu`]): white noise and bias random
//! walk on the IMU, noise on the magnetometer, barometer and GPS, and the GPS
//! delay. Each parameter is declared once in [`SensorParams`].
//!
//! Discretisation (as Gazebo Classic's IMU plugin does it): a noise density σ_c
//! [unit/√Hz] sampled every dt gives white noise of σ_c/√dt; a random walk σ_b
//! [unit/s/√Hz] moves the bias by σ_b·√dt·N(0, 1) per sample. With every noise
//! parameter 0 ([`SensorParams::noiseless`]) each reading is an exact function of
//! the true state (the GPS of the state `gps_delay` earlier).

use std::collections::VecDeque;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rotorsim_bridge::frames;
use rotorsim_bridge::vehicle::sensors::{isa, true_imu, Imu};
use rotorsim_model::param_table;
use rotorsim_model::QuadPlant;

param_table! {
    /// Sensor rates, errors and the earth field at home. IMU and magnetometer
    /// noise, random walk and rate are those PX4 SITL's Gazebo Classic iris sets
    /// (PX4-SITL_gazebo-classic `models/iris/iris.sdf`, its IMU and magnetometer
    /// plugins); GPS rate and delay and the baro rate are Gazebo Classic's; the
    /// barometer and GPS noise magnitudes are rotorsim's choice.
    pub struct SensorParams {
        gyro_noise_density: "rad/(s.Hz0.5)" = 1.8665e-4, [0.0, 1.0], fixed, "Gyroscope white-noise density (Gazebo Classic iris)";
        gyro_random_walk: "rad/(s2.Hz0.5)" = 3.8785e-5, [0.0, 1.0], fixed, "Gyroscope bias random walk (Gazebo Classic iris)";
        accel_noise_density: "m/(s2.Hz0.5)" = 1.86e-3, [0.0, 10.0], fixed, "Accelerometer white-noise density (Gazebo Classic iris)";
        accel_random_walk: "m/(s3.Hz0.5)" = 6e-3, [0.0, 10.0], fixed, "Accelerometer bias random walk (Gazebo Classic iris)";
        mag_noise_density: "G/Hz0.5" = 4e-4, [0.0, 1.0], fixed, "Magnetometer white-noise density (Gazebo Classic iris)";
        mag_random_walk: "G.Hz0.5" = 6.4e-6, [0.0, 1.0], fixed, "Magnetometer bias random walk, a step of mag_random_walk sqrt(1/mag_rate) N(0, 1) per sample (Gazebo Classic iris)";
        baro_noise: "hPa" = 0.01, [0.0, 100.0], fixed, "Barometer white noise per sample, 1 Pa (about 8 cm; rotorsim's choice)";
        gps_pos_noise: "m" = 0.05, [0.0, 100.0], fixed, "GPS position white noise per fix and axis (rotorsim's choice)";
        gps_vel_noise: "m/s" = 0.05, [0.0, 100.0], fixed, "GPS velocity white noise per fix and axis (rotorsim's choice)";
        gps_delay: "s" = 0.12, [0.0, 2.0], fixed, "GPS measurement delay (Gazebo Classic default)";
        gps_rate: "Hz" = 5.0, [0.1, 250.0], fixed, "GPS fix rate (Gazebo Classic default)";
        baro_rate: "Hz" = 50.0, [0.1, 250.0], fixed, "Barometer rate (Gazebo Classic default)";
        mag_rate: "Hz" = 100.0, [0.1, 250.0], fixed, "Magnetometer rate (Gazebo Classic iris)";
        mag_declination: "deg" = 3.0, [-180.0, 180.0], fixed, "Magnetic declination at home, east positive (about the WMM value at 47.40 N, 8.55 E)";
        mag_inclination: "deg" = 63.4, [-90.0, 90.0], fixed, "Magnetic inclination at home, down positive (about the WMM value at 47.40 N, 8.55 E)";
        mag_strength: "G" = 0.48, [0.0, 1.0], fixed, "Magnetic field strength at home (about the WMM value at 47.40 N, 8.55 E)";
    }
}

impl SensorParams {
    /// The same rates, delay and field with every noise and random walk 0.
    pub fn noiseless(&self) -> Self {
        SensorParams {
            gyro_noise_density: 0.0,
            gyro_random_walk: 0.0,
            accel_noise_density: 0.0,
            accel_random_walk: 0.0,
            mag_noise_density: 0.0,
            mag_random_walk: 0.0,
            baro_noise: 0.0,
            gps_pos_noise: 0.0,
            gps_vel_noise: 0.0,
            ..self.clone()
        }
    }

    /// The earth field in NED [gauss] from declination, inclination and strength.
    pub fn field_ned(&self) -> [f64; 3] {
        let (sd, cd) = self.mag_declination.to_radians().sin_cos();
        let (si, ci) = self.mag_inclination.to_radians().sin_cos();
        let s = self.mag_strength;
        [s * ci * cd, s * ci * sd, s * si]
    }
}

/// One barometer reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Baro {
    /// Absolute pressure [hPa].
    pub pressure_hpa: f64,
    /// Pressure altitude [m] (ISA inverse of the reading).
    pub altitude: f64,
    /// Temperature [°C].
    pub temperature_c: f64,
}

/// One GPS fix: local NED position and velocity of the (delayed) true state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fix {
    pub pos_ned: [f64; 3],
    pub vel_ned: [f64; 3],
}

/// The sensor error state of one vehicle (its own seeded stream).
pub struct SensorModel {
    pub p: SensorParams,
    rng: ChaCha8Rng,
    gyro_bias: [f64; 3],
    accel_bias: [f64; 3],
    mag_bias: [f64; 3],
    /// (time [µs], true position and velocity NED) for the GPS delay.
    history: VecDeque<(u64, Fix)>,
}

impl SensorModel {
    pub fn new(p: SensorParams, seed: u64) -> Self {
        SensorModel {
            p,
            rng: ChaCha8Rng::seed_from_u64(seed),
            gyro_bias: [0.0; 3],
            accel_bias: [0.0; 3],
            mag_bias: [0.0; 3],
            history: VecDeque::new(),
        }
    }

    fn n(&mut self) -> f64 {
        StandardNormal.sample(&mut self.rng)
    }

    fn n3(&mut self, sigma: f64) -> [f64; 3] {
        if sigma == 0.0 {
            return [0.0; 3];
        }
        [self.n() * sigma, self.n() * sigma, self.n() * sigma]
    }

    /// Accelerometer and gyroscope (body FRD) sampled every `dt`, and the true
    /// magnetometer (its noise is added at its own rate by [`SensorModel::mag`]).
    pub fn imu(&mut self, plant: &QuadPlant, omega_cmd: &[f64; 4], dt: f64) -> Imu {
        let t = true_imu(plant, omega_cmd, plant.params.g, self.p.field_ned());
        let sq = dt.sqrt();
        let wb = self.n3(self.p.gyro_random_walk * sq);
        let ab = self.n3(self.p.accel_random_walk * sq);
        for i in 0..3 {
            self.gyro_bias[i] += wb[i];
            self.accel_bias[i] += ab[i];
        }
        let wn = self.n3(self.p.gyro_noise_density / sq);
        let an = self.n3(self.p.accel_noise_density / sq);
        Imu {
            acc: std::array::from_fn(|i| t.acc[i] + self.accel_bias[i] + an[i]),
            gyro: std::array::from_fn(|i| t.gyro[i] + self.gyro_bias[i] + wn[i]),
            mag: t.mag,
        }
    }

    /// Magnetometer reading [gauss] from the true body field.
    pub fn mag(&mut self, true_mag: [f64; 3]) -> [f64; 3] {
        let s = self.p.mag_noise_density * self.p.mag_rate.sqrt();
        let walk = self.n3(self.p.mag_random_walk / self.p.mag_rate.sqrt());
        for (b, w) in self.mag_bias.iter_mut().zip(walk) {
            *b += w;
        }
        let e = self.n3(s);
        std::array::from_fn(|i| true_mag[i] + self.mag_bias[i] + e[i])
    }

    /// Barometer reading at `amsl` [m].
    pub fn baro(&mut self, amsl: f64) -> Baro {
        let (pa, t) = isa(amsl);
        let noise = if self.p.baro_noise > 0.0 {
            self.n() * self.p.baro_noise
        } else {
            0.0
        };
        let hpa = pa / 100.0 + noise;
        Baro {
            pressure_hpa: hpa,
            altitude: isa_altitude(hpa * 100.0),
            temperature_c: t - 273.15,
        }
    }

    /// Record the true position and velocity at `t_us` (every step).
    pub fn record(&mut self, t_us: u64, pos_ned: [f64; 3], vel_ned: [f64; 3]) {
        self.history.push_back((t_us, Fix { pos_ned, vel_ned }));
        let keep = (self.p.gps_delay * 1e6) as u64 + 1_000_000;
        while self.history.front().is_some_and(|(t, _)| t + keep < t_us) {
            self.history.pop_front();
        }
    }

    /// The GPS fix at `t_us`: the latest recorded state at or before
    /// `t_us − gps_delay`, plus noise (None before the first such state).
    pub fn gps(&mut self, t_us: u64) -> Option<Fix> {
        let delay = (self.p.gps_delay * 1e6).round() as u64;
        let at = t_us.checked_sub(delay)?;
        let fix = self
            .history
            .iter()
            .rev()
            .find(|(t, _)| *t <= at)
            .map(|(_, f)| *f)?;
        let pn = self.n3(self.p.gps_pos_noise);
        let vn = self.n3(self.p.gps_vel_noise);
        Some(Fix {
            pos_ned: std::array::from_fn(|i| fix.pos_ned[i] + pn[i]),
            vel_ned: std::array::from_fn(|i| fix.vel_ned[i] + vn[i]),
        })
    }
}

/// ISA troposphere altitude [m] of a pressure [Pa] (inverse of [`isa`]).
pub fn isa_altitude(pa: f64) -> f64 {
    (288.15 - 288.15 * (pa / 101_325.0).powf(1.0 / 5.255_88)) / 0.0065
}

/// NED position and velocity of a plant state.
pub fn ned_pos_vel(s: &[f64; 12]) -> ([f64; 3], [f64; 3]) {
    (
        frames::enu_to_ned([s[0], s[1], s[2]]),
        frames::enu_to_ned([s[6], s[7], s[8]]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use rotorsim_model::quadrotor::QuadParams;

    #[test]
    fn noiseless_sensors_are_the_true_state_at_rest() {
        let p = QuadParams::iris();
        let plant = QuadPlant::new(p.clone(), &[0.0; 12]);
        let sp = SensorParams::default().noiseless();
        let mut s = SensorModel::new(sp.clone(), 1);
        let m = s.imu(&plant, &[0.0; 4], 0.004);
        assert_eq!(m.acc[0], 0.0);
        assert_eq!(m.acc[1], 0.0);
        assert!((m.acc[2] + p.g).abs() < 1e-12, "{:?}", m.acc);
        assert!(m.gyro.iter().all(|w| *w == 0.0));
        // facing East (internal yaw 0 = NED yaw 90 deg): the field's north part is on body -y
        let f = sp.field_ned();
        let strength = m.mag.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!((strength - 0.48).abs() < 1e-12);
        assert!((m.mag[2] - f[2]).abs() < 1e-12);
        assert!((s.mag(m.mag)[1] + f[0]).abs() < 1e-12);
        // 488 m AMSL: 955.98 hPa
        let b = s.baro(488.0);
        assert!((b.pressure_hpa - 955.98).abs() < 0.01, "{b:?}");
        assert!((b.altitude - 488.0).abs() < 1e-6);
        // GPS: the state gps_delay ago
        for k in 0..100u64 {
            s.record(k * 4000, [k as f64, 0.0, 0.0], [1.0, 0.0, 0.0]);
        }
        let fix = s.gps(99 * 4000).unwrap();
        assert_eq!(fix.pos_ned[0], 99.0 - 30.0);
    }

    #[test]
    fn noise_has_the_discretised_density_and_is_seeded() {
        let p = QuadParams::iris();
        let plant = QuadPlant::new(p.clone(), &[0.0; 12]);
        let sp = SensorParams {
            gyro_random_walk: 0.0,
            accel_random_walk: 0.0,
            ..SensorParams::default()
        };
        let mut s = SensorModel::new(sp.clone(), 7);
        let n = 20_000;
        let xs: Vec<f64> = (0..n)
            .map(|_| s.imu(&plant, &[0.0; 4], 0.004).gyro[0])
            .collect();
        let sd = (xs.iter().map(|x| x * x).sum::<f64>() / n as f64).sqrt();
        let want = sp.gyro_noise_density / 0.004f64.sqrt();
        assert!((sd / want - 1.0).abs() < 0.03, "{sd} vs {want}");
        let mut a = SensorModel::new(sp.clone(), 7);
        assert_eq!(a.imu(&plant, &[0.0; 4], 0.004).gyro[0], xs[0]);
    }

    #[test]
    fn the_docs_table_lists_every_sensor_parameter_as_declared() {
        use rotorsim_model::params::ParamTable;
        let doc = include_str!("../../docs/autopilot-sim.md");
        for v in SensorParams::VARS {
            let row = doc
                .lines()
                .find(|l| l.starts_with(&format!("| `{}` |", v.name)))
                .unwrap_or_else(|| panic!("docs/autopilot-sim.md has no row for {}", v.name));
            let cells: Vec<&str> = row.split('|').map(str::trim).collect();
            assert_eq!(cells[2], v.unit, "{}", v.name);
            let d: f64 = cells[3].parse().unwrap();
            assert!(
                (d - v.start).abs() <= 1e-12 * v.start.abs().max(1.0),
                "{}",
                v.name
            );
        }
    }
}

//! rotorsim under a real autopilot: the model crate's plant behind PX4's
//! simulator MAVLink API ([`px4`], `rotorsim px4-sim`) and ArduPilot's JSON SITL
//! backend ([`ardupilot`], `rotorsim ardupilot-sim`).
//!
//! The plant is [`rotorsim_model::QuadPlant`] (seed 000 eq. 1, the same
//! `QuadPlant::advance` the closed loop and the plant FMU step); the frames are
//! the bridge's [`rotorsim_bridge::frames`] (the only ENU↔NED conversion) and the
//! true IMU is the bridge's [`rotorsim_bridge::vehicle::sensors`]. This crate
//! adds the airframe map from autopilot motor outputs to rotor speeds
//! ([`airframe`]), the sensor errors ([`sensors`]) and the two wire protocols.
//! The cores (`Px4Sim`, `ArduSim`) are pure state machines; only `serve` does I/O.

pub mod airframe;
pub mod ardupilot;
pub mod px4;
pub mod sensors;

/// Fixed lockstep step of PX4's simulator API [s] (Gazebo Classic's 250 Hz).
pub const PX4_DT: f64 = 0.004;
/// RK4 sub-steps per 4 ms step (1 ms, the bridge's integration step).
pub const SUBSTEPS: usize = 4;

/// How long a blocking wait of `serve` (accept, a read) lasts at most before it
/// looks at the stop flag again, so that SIGINT or SIGTERM ends a run within
/// this time and its summary is still printed.
pub const STOP_POLL: std::time::Duration = std::time::Duration::from_millis(50);

/// The log line of a touchdown faster than the plant's `crash_speed`: the plant
/// then rests on the ground, level and still, which an autopilot reads as a
/// landing, so the line is the user's only sign of it before the summary.
pub fn crash_line(sim: &str, impact_speed: f64, crash_speed: f64, t_us: u64) -> String {
    format!(
        "{sim}: crashed at t = {t_us} us: touchdown at {impact_speed:.2} m/s, faster than \
         crash_speed {crash_speed} m/s; the vehicle now rests on the ground"
    )
}

//! The navigator's commands, as PX4 handles them for a multicopter: go to a
//! location (DO_REPOSITION, NAV_LOITER_UNLIM, DO_CHANGE_ALTITUDE), orbit
//! (DO_ORBIT with ORBIT_EXECUTION_STATUS), the speed of position flight
//! (DO_CHANGE_SPEED), heading (CONDITION_YAW, DO_SET_ROI_*), pause and
//! continue, home (DO_SET_HOME, GET_HOME_POSITION, SET_GPS_GLOBAL_ORIGIN) and
//! the return destination (home or the closest rally point).
//!
//! Positions are internal ENU metres from the local origin (`cfg.home`, the
//! global origin of the tangent plane); home is a point in that frame.

use std::f64::consts::{FRAC_PI_2, PI};

use mavlink::dialects::common::*;

use super::commands::Answer;
use super::orbit::Orbit;
use super::{Mode, Vehicle};
use crate::frames;
use crate::prefilter::Limits;

/// DO_REPOSITION param2 bit: switch to Hold (MAV_DO_REPOSITION_FLAGS_CHANGE_MODE).
const REPOSITION_CHANGE_MODE: u32 = 1;

/// Navigator state: speed override, heading, region of interest, orbit, home
/// and the return destination.
#[derive(Clone, Debug)]
pub(super) struct Nav {
    /// Horizontal speed of position flight set by DO_CHANGE_SPEED or
    /// DO_REPOSITION (None: MPC_XY_VEL_MAX).
    pub(super) cruise: Option<f64>,
    /// Heading to hold in Hold and Mission (ENU), from DO_REPOSITION or CONDITION_YAW.
    pub(super) yaw: Option<f64>,
    /// CONDITION_YAW's turn rate [rad/s].
    yaw_speed: Option<f64>,
    /// Point to face (ENU), from DO_SET_ROI_LOCATION.
    pub(super) roi: Option<[f64; 3]>,
    pub(super) orbit: Option<Orbit>,
    /// The mission was paused by DO_PAUSE_CONTINUE.
    pub(super) paused_mission: bool,
    /// Home (ENU): set at arming, or by DO_SET_HOME.
    pub(super) home: [f64; 3],
    home_set_by_user: bool,
    /// Where RTL goes: home or the closest rally point, chosen when it starts.
    pub(super) rtl_dest: [f64; 3],
}

impl Nav {
    pub(super) fn new(home: [f64; 3]) -> Self {
        Nav {
            cruise: None,
            yaw: None,
            yaw_speed: None,
            roi: None,
            orbit: None,
            paused_mission: false,
            home,
            home_set_by_user: false,
            rtl_dest: home,
        }
    }
}

/// A coordinate a command leaves unset: NaN (COMMAND_LONG) or INT32_MAX (COMMAND_INT).
fn unset_int(v: i32) -> bool {
    v == i32::MAX
}

impl Vehicle {
    /// The navigator's commands; None for a command that is not one of them.
    pub(super) fn nav_command(
        &mut self,
        link: usize,
        from: (u8, u8),
        cmd: MavCmd,
        p: &[f32; 7],
        int: Option<(i32, i32, MavFrame)>,
    ) -> Option<Answer> {
        use MavCmd::*;
        Some(Answer::Ack(match cmd {
            MAV_CMD_DO_REPOSITION => self.reposition(p, int),
            MAV_CMD_DO_ORBIT => self.start_orbit(p, int),
            MAV_CMD_DO_CHANGE_SPEED => self.change_speed(p[0], p[1]),
            MAV_CMD_DO_SET_HOME => self.set_home_command(p, int),
            MAV_CMD_NAV_LOITER_UNLIM => self.loiter_unlimited(p, int),
            MAV_CMD_DO_CHANGE_ALTITUDE => self.change_altitude(p[0], p[1]),
            MAV_CMD_CONDITION_YAW => self.condition_yaw(p),
            MAV_CMD_DO_SET_ROI_LOCATION => self.set_roi(p, int),
            MAV_CMD_DO_SET_ROI_NONE => {
                self.nav.roi = None;
                MavResult::MAV_RESULT_ACCEPTED
            }
            // the older forms: param1 MAV_ROI (0 none, 3 location)
            MAV_CMD_DO_SET_ROI | MAV_CMD_NAV_ROI => match p[0] as u32 {
                0 => {
                    self.nav.roi = None;
                    MavResult::MAV_RESULT_ACCEPTED
                }
                3 => self.set_roi(p, int),
                _ => MavResult::MAV_RESULT_UNSUPPORTED,
            },
            MAV_CMD_DO_PAUSE_CONTINUE => self.pause_continue(p[0]),
            MAV_CMD_DO_LAND_START => self.land_start(),
            MAV_CMD_DO_SET_MISSION_CURRENT => self.set_mission_current(p[0], p[1]),
            MAV_CMD_GET_HOME_POSITION => {
                self.ack(link, from, cmd, MavResult::MAV_RESULT_ACCEPTED);
                let m = self.home_position();
                self.send(Some(link), m);
                return Some(Answer::Sent);
            }
            _ => return None,
        }))
    }

    // ------------------------------------------------------------ positions

    /// Home's altitude AMSL [m].
    fn home_amsl(&self) -> f64 {
        self.cfg.home.alt_m + self.nav.home[2]
    }

    /// A commanded global position as ENU components, None where the command
    /// leaves it unset (keep the current one). COMMAND_LONG: param5/6 degrees,
    /// param7 m AMSL (PX4); COMMAND_INT: x/y in 1e-7 degrees and its frame.
    /// Err: a frame that is not global. `frame_alt`: read a COMMAND_INT's
    /// altitude in its frame; false reads it as AMSL whatever the frame, as PX4's
    /// receiver does (MAVSDK's do_orbit sends an AMSL altitude in the default
    /// relative frame).
    pub(super) fn command_position(
        &self,
        p: &[f32; 7],
        int: Option<(i32, i32, MavFrame)>,
        frame_alt: bool,
    ) -> Result<[Option<f64>; 3], MavResult> {
        use MavFrame::*;
        let (lat, lon, alt_amsl) = match int {
            None => {
                let amsl = (p[6].is_finite()).then_some(p[6] as f64);
                let ll =
                    (p[4].is_finite() && p[5].is_finite()).then_some((p[4] as f64, p[5] as f64));
                (ll.map(|l| l.0), ll.map(|l| l.1), amsl)
            }
            Some((x, y, frame)) => {
                let z = p[6].is_finite().then_some(p[6] as f64);
                let amsl = match frame {
                    _ if !frame_alt => z,
                    MAV_FRAME_GLOBAL | MAV_FRAME_GLOBAL_INT => z,
                    MAV_FRAME_GLOBAL_RELATIVE_ALT | MAV_FRAME_GLOBAL_RELATIVE_ALT_INT => {
                        z.map(|z| z + self.home_amsl())
                    }
                    // flat ground at the origin's altitude
                    MAV_FRAME_GLOBAL_TERRAIN_ALT | MAV_FRAME_GLOBAL_TERRAIN_ALT_INT => {
                        z.map(|z| z + self.cfg.home.alt_m)
                    }
                    _ => return Err(MavResult::MAV_RESULT_UNSUPPORTED),
                };
                let set = !(unset_int(x) || unset_int(y));
                let lat = set.then_some(x as f64 * 1e-7);
                let lon = set.then_some(y as f64 * 1e-7);
                (lat, lon, amsl)
            }
        };
        let o = self.cfg.home;
        let (e, n) = match (lat, lon) {
            (Some(lat), Some(lon)) => {
                if !(-90.0..=90.0).contains(&lat) || !(-180.0..=180.0).contains(&lon) {
                    return Err(MavResult::MAV_RESULT_DENIED);
                }
                let ned = o.global_to_ned(lat, lon, o.alt_m);
                (Some(ned[1]), Some(ned[0]))
            }
            _ => (None, None),
        };
        Ok([e, n, alt_amsl.map(|a| a - o.alt_m)])
    }

    /// `c` with the unset components taken from `here`.
    pub(super) fn fill(c: [Option<f64>; 3], here: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| c[i].unwrap_or(here[i]))
    }

    /// A target the vehicle may fly to: inside the geofence and above the ground.
    pub(super) fn check_target(&mut self, t: [f64; 3]) -> Result<(), MavResult> {
        if !t.iter().all(|x| x.is_finite()) || t[2] < 0.0 || t[2] > 1e4 {
            self.reject_value("navigation target");
            return Err(MavResult::MAV_RESULT_DENIED);
        }
        if !self.in_fence(t) {
            self.fence_reject();
            return Err(MavResult::MAV_RESULT_DENIED);
        }
        Ok(())
    }

    // ------------------------------------------------------------ go to

    /// Hold at `target` (flying there at the cruise speed); take off first when
    /// armed on the ground, as PX4's navigator does for a reposition.
    fn go_to(&mut self, target: [f64; 3]) -> MavResult {
        if !self.armed {
            self.text(
                MavSeverity::MAV_SEVERITY_WARNING,
                "Reposition denied: disarmed",
            );
            return MavResult::MAV_RESULT_DENIED;
        }
        if !self.flying {
            if target[2] < 0.5 {
                return MavResult::MAV_RESULT_DENIED;
            }
            self.start_flying();
        }
        self.nav.orbit = None;
        self.nav.paused_mission = false;
        self.hold_pos = target;
        self.set_mode(Mode::Hold);
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// DO_REPOSITION: param1 ground speed (≤ 0 or NaN: the default when entering
    /// Hold, else unchanged), param2 flags (bit 0, change to Hold, is required,
    /// as in PX4), param4 yaw [rad] (PX4 and MAVSDK use radians; NaN: unchanged),
    /// param5..7 the position (unset components: the current reference; all
    /// unset: stop and hold here).
    fn reposition(&mut self, p: &[f32; 7], int: Option<(i32, i32, MavFrame)>) -> MavResult {
        let c = match self.command_position(p, int, true) {
            Ok(c) => c,
            Err(r) => return r,
        };
        if !(p[1].is_finite() && p[1] as u32 == REPOSITION_CHANGE_MODE) {
            return MavResult::MAV_RESULT_UNSUPPORTED;
        }
        let base = if self.mode == Mode::Hold {
            self.hold_pos
        } else {
            self.ref_or_pos()
        };
        let target = Self::fill(c, base);
        if let Err(r) = self.check_target(target) {
            return r;
        }
        if p[0].is_finite() && p[0] > 0.0 {
            self.nav.cruise = Some(p[0] as f64);
        } else if self.mode != Mode::Hold {
            self.nav.cruise = None;
        }
        let r = self.go_to(target);
        if r == MavResult::MAV_RESULT_ACCEPTED && p[3].is_finite() {
            self.nav.yaw = Some(frames::yaw_ned_to_enu(p[3] as f64));
        }
        r
    }

    /// NAV_LOITER_UNLIM as a command: hold at the given position (unset: here).
    fn loiter_unlimited(&mut self, p: &[f32; 7], int: Option<(i32, i32, MavFrame)>) -> MavResult {
        let c = match self.command_position(p, int, true) {
            Ok(c) => c,
            Err(r) => return r,
        };
        if !self.flying {
            return MavResult::MAV_RESULT_DENIED;
        }
        let target = Self::fill(c, self.ref_or_pos());
        if let Err(r) = self.check_target(target) {
            return r;
        }
        self.go_to(target)
    }

    /// DO_CHANGE_ALTITUDE: param1 altitude, param2 its frame (MAV_FRAME; global
    /// is AMSL, relative is above home); hold here at that altitude.
    fn change_altitude(&mut self, alt: f32, frame: f32) -> MavResult {
        if !self.flying || !alt.is_finite() {
            return MavResult::MAV_RESULT_DENIED;
        }
        let z = match frame as u32 {
            f if f == MavFrame::MAV_FRAME_GLOBAL as u32
                || f == MavFrame::MAV_FRAME_GLOBAL_INT as u32 =>
            {
                alt as f64 - self.cfg.home.alt_m
            }
            f if f == MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT as u32
                || f == MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT as u32 =>
            {
                alt as f64 + self.nav.home[2]
            }
            _ => return MavResult::MAV_RESULT_UNSUPPORTED,
        };
        let mut target = self.ref_or_pos();
        if self.mode == Mode::Hold {
            target = self.hold_pos;
        }
        target[2] = z;
        if let Err(r) = self.check_target(target) {
            return r;
        }
        self.go_to(target)
    }

    // ------------------------------------------------------------ speed

    /// DO_CHANGE_SPEED as PX4's navigator reads it: param2 > 0 sets the
    /// horizontal speed of position flight, anything else (−1 included) returns
    /// to the default; param1 (air or ground speed) is not told apart on a
    /// multicopter. Always accepted.
    fn change_speed(&mut self, _kind: f32, speed: f32) -> MavResult {
        self.nav.cruise = (speed.is_finite() && speed > 0.0).then(|| (speed as f64).min(50.0));
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// The prefilter's limits of this period: the MPC_* parameters, lowered by
    /// DO_CHANGE_SPEED outside offboard (PX4 applies it to the navigator's
    /// modes), and CONDITION_YAW's turn rate.
    pub(super) fn nav_limits(&mut self) {
        let d = Limits::default();
        let l = &mut self.pf.limits;
        let vmax = self.params.get("MPC_XY_VEL_MAX");
        let up = self.params.get("MPC_Z_VEL_MAX_UP");
        let down = self.params.get("MPC_Z_VEL_MAX_DN");
        if self.mode == Mode::Offboard {
            (l.v_max_xy, l.v_max_up, l.v_max_down) = (vmax, up, down);
            l.yaw_rate_max = d.yaw_rate_max;
        } else {
            l.v_max_xy = self.nav.cruise.map_or(vmax, |c| c.min(vmax));
            (l.v_max_up, l.v_max_down) = (up, down);
            l.yaw_rate_max = self
                .nav
                .yaw_speed
                .map_or(d.yaw_rate_max, |r| r.min(d.yaw_rate_max));
        }
    }

    // ------------------------------------------------------------ heading

    /// CONDITION_YAW: param1 angle [deg], param2 rate [deg/s] (0: default),
    /// param3 direction (−1 counter-clockwise, 1 clockwise; relative only),
    /// param4 0 absolute (from North) or 1 relative to the current heading.
    fn condition_yaw(&mut self, p: &[f32; 7]) -> MavResult {
        if !self.flying || !matches!(self.mode, Mode::Hold | Mode::Mission) {
            return MavResult::MAV_RESULT_DENIED;
        }
        if !p[0].is_finite() || !(p[1].is_finite() || p[1].is_nan()) {
            self.reject_value("CONDITION_YAW");
            return MavResult::MAV_RESULT_DENIED;
        }
        let current_ned = frames::yaw_enu_to_ned(self.pf.sp.yaw);
        let angle = (p[0] as f64).to_radians();
        let yaw_ned = if p[3] >= 0.5 {
            let dir = if p[2] < 0.0 { -1.0 } else { 1.0 };
            current_ned + dir * angle
        } else {
            angle
        };
        self.nav.yaw = Some(frames::yaw_ned_to_enu(yaw_ned));
        self.nav.yaw_speed = (p[1].is_finite() && p[1] > 0.0).then(|| (p[1] as f64).to_radians());
        self.nav.roi = None;
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// DO_SET_ROI_LOCATION: face the point param5..7 in Hold, Mission and RTL.
    fn set_roi(&mut self, p: &[f32; 7], int: Option<(i32, i32, MavFrame)>) -> MavResult {
        match self.command_position(p, int, true) {
            Ok([Some(e), Some(n), z]) => {
                self.nav.roi = Some([e, n, z.unwrap_or(0.0)]);
                MavResult::MAV_RESULT_ACCEPTED
            }
            Ok(_) => MavResult::MAV_RESULT_DENIED,
            Err(r) => r,
        }
    }

    /// Yaw target and yaw-rate feed-forward of this period (modes other than offboard).
    pub(super) fn nav_yaw(&self) -> (f64, f64) {
        if let (Mode::Orbit, Some(o)) = (self.mode, &self.nav.orbit) {
            let phase = o.phase(self.t());
            let rate = o.rate();
            return match o.yaw_behaviour {
                OrbitYawBehaviour::ORBIT_YAW_BEHAVIOUR_HOLD_FRONT_TO_CIRCLE_CENTER => {
                    (phase + PI, rate)
                }
                OrbitYawBehaviour::ORBIT_YAW_BEHAVIOUR_HOLD_FRONT_TANGENT_TO_CIRCLE => {
                    (phase + FRAC_PI_2 * rate.signum(), rate)
                }
                OrbitYawBehaviour::ORBIT_YAW_BEHAVIOUR_HOLD_INITIAL_HEADING => (o.initial_yaw, 0.0),
                _ => (self.pf.sp.yaw, 0.0),
            };
        }
        if let (Some(roi), Mode::Hold | Mode::Mission | Mode::Rtl) = (self.nav.roi, self.mode) {
            let d = [roi[0] - self.pf.sp.pos[0], roi[1] - self.pf.sp.pos[1]];
            if d[0].hypot(d[1]) > 1.0 {
                return (d[1].atan2(d[0]), 0.0);
            }
        }
        match (self.mode, self.nav.yaw) {
            (Mode::Hold | Mode::Mission, Some(y)) => (y, 0.0),
            _ => (self.pf.sp.yaw, 0.0),
        }
    }

    // ------------------------------------------------------------ pause

    /// DO_PAUSE_CONTINUE: param1 0 holds where the vehicle is (a mission is
    /// paused), 1 resumes the paused mission.
    fn pause_continue(&mut self, p1: f32) -> MavResult {
        if !self.flying {
            return MavResult::MAV_RESULT_DENIED;
        }
        if p1 < 0.5 {
            self.nav.paused_mission = self.mode == Mode::Mission || self.nav.paused_mission;
            self.enter_hold();
            MavResult::MAV_RESULT_ACCEPTED
        } else if self.nav.paused_mission {
            self.nav.paused_mission = false;
            let m = Mode::Mission.custom_mode();
            self.request_mode((m >> 16) & 0xff, (m >> 24) & 0xff)
        } else {
            MavResult::MAV_RESULT_DENIED
        }
    }

    // ------------------------------------------------------------ home and origin

    /// DO_SET_HOME: param1 > 0.5 uses the current position, else param5..7
    /// (lat, lon, altitude AMSL; all needed, as in PX4).
    fn set_home_command(&mut self, p: &[f32; 7], int: Option<(i32, i32, MavFrame)>) -> MavResult {
        let home = if p[0] > 0.5 {
            let here = self.pos();
            [here[0], here[1], here[2].max(0.0)]
        } else {
            match self.command_position(p, int, false) {
                Ok([Some(e), Some(n), Some(u)]) => [e, n, u],
                Ok(_) => return MavResult::MAV_RESULT_DENIED,
                Err(r) => return r,
            }
        };
        if !home.iter().all(|x| x.is_finite() && x.abs() < 1e6) {
            self.reject_value("home");
            return MavResult::MAV_RESULT_DENIED;
        }
        self.nav.home = home;
        self.nav.home_set_by_user = true;
        let m = self.home_position();
        self.send(None, m);
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// Home follows the vehicle at arming unless a client set it.
    pub(super) fn home_at_arming(&mut self) {
        if !self.nav.home_set_by_user {
            let here = self.pos();
            self.nav.home = [here[0], here[1], here[2].max(0.0)];
            let m = self.home_position();
            self.send(None, m);
        }
    }

    pub(super) fn home_position(&self) -> MavMessage {
        let h = self.nav.home;
        let ned = frames::enu_to_ned(h);
        let (lat, lon, alt) = self.cfg.home.ned_to_global(ned);
        MavMessage::HOME_POSITION(HOME_POSITION_DATA {
            latitude: (lat * 1e7).round() as i32,
            longitude: (lon * 1e7).round() as i32,
            altitude: (alt * 1000.0).round() as i32,
            x: ned[0] as f32,
            y: ned[1] as f32,
            z: ned[2] as f32,
            q: [1.0, 0.0, 0.0, 0.0],
            approach_x: 0.0,
            approach_y: 0.0,
            approach_z: 0.0,
            time_usec: (self.t() * 1e6) as u64,
        })
    }

    /// SET_GPS_GLOBAL_ORIGIN: move the global origin of the local frame (on the
    /// ground only: PX4's estimator resets its origin there).
    pub(super) fn set_gps_origin(&mut self, d: &SET_GPS_GLOBAL_ORIGIN_DATA) {
        let (lat, lon, alt) = (
            d.latitude as f64 * 1e-7,
            d.longitude as f64 * 1e-7,
            d.altitude as f64 * 1e-3,
        );
        let home = match frames::Home::new(lat, lon, alt) {
            Ok(h) if !self.flying => h,
            _ => {
                self.reject_value("SET_GPS_GLOBAL_ORIGIN");
                return;
            }
        };
        self.cfg.home = home;
        let m = self.gps_global_origin();
        self.send(None, m);
    }

    pub(super) fn gps_global_origin(&self) -> MavMessage {
        let o = self.cfg.home;
        MavMessage::GPS_GLOBAL_ORIGIN(GPS_GLOBAL_ORIGIN_DATA {
            latitude: (o.lat_deg * 1e7).round() as i32,
            longitude: (o.lon_deg * 1e7).round() as i32,
            altitude: (o.alt_m * 1000.0).round() as i32,
            time_usec: (self.t() * 1e6) as u64,
        })
    }

    // ------------------------------------------------------------ return

    /// TIME_ESTIMATE_TO_TARGET [s] (−1: landed or unknown): `safe_return` for an
    /// RTL from here (climb to the return altitude, fly to the closest of home
    /// and the rally points at the cruise speed, descend at MPC_LAND_SPEED),
    /// `land` for a landing here; the mission's items are not estimated.
    pub(super) fn time_estimates(&self) -> MavMessage {
        let (safe_return, land) = if self.flying {
            let here = self.pos();
            let dest = self.return_destination();
            let d = |p: &[f64; 3]| (p[0] - here[0]).hypot(p[1] - here[1]);
            let l = self.pf.limits;
            let alt = (self.nav.home[2] + self.params.get("RTL_RETURN_ALT")).max(here[2]);
            let sink = self.params.get("MPC_LAND_SPEED");
            let climb = (alt - here[2]) / l.v_max_up;
            let cruise = d(&dest) / l.v_max_xy;
            (
                (climb + cruise + alt / sink).round() as i32,
                (here[2] / sink).round() as i32,
            )
        } else {
            (-1, -1)
        };
        MavMessage::TIME_ESTIMATE_TO_TARGET(TIME_ESTIMATE_TO_TARGET_DATA {
            safe_return,
            land,
            mission_next_item: -1,
            mission_end: -1,
            commanded_action: -1,
        })
    }

    /// Home or the rally point closest to the vehicle (horizontally).
    fn return_destination(&self) -> [f64; 3] {
        let here = self.pos();
        let d = |p: &[f64; 3]| (p[0] - here[0]).hypot(p[1] - here[1]);
        self.rally_points().into_iter().fold(
            self.nav.home,
            |best, r| if d(&r) < d(&best) { r } else { best },
        )
    }

    /// RTL's destination: home or the closest rally point, whichever is nearer
    /// (PX4's RTL_TYPE 0: the closest safe point other than a mission landing).
    pub(super) fn choose_rtl_destination(&mut self) {
        let best = self.return_destination();
        self.nav.rtl_dest = [best[0], best[1], 0.0];
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;
    use MavCmd::*;
    use MavResult::*;

    #[test]
    fn reposition_as_command_int_flies_there_and_holds() {
        let mut v = vehicle();
        hover(&mut v);
        let (x, y) = latlon(&v, 6.0, -4.0);
        let r = cmd_int(
            &mut v,
            MAV_CMD_DO_REPOSITION,
            [-1.0, 1.0, 0.0, std::f32::consts::FRAC_PI_2],
            x,
            y,
            4.0,
            MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        );
        assert_eq!(r, Some(MAV_RESULT_ACCEPTED));
        run(&mut v, 15.0);
        let p = v.ned_position();
        let err = ((p[0] - 6.0).powi(2) + (p[1] + 4.0).powi(2) + (p[2] + 4.0).powi(2)).sqrt();
        let yaw = frames::yaw_enu_to_ned(v.cl.plant.state()[5]).to_degrees();
        println!("at {p:?}, error {err:.3} m, yaw {yaw:.1} deg");
        assert!(err < 0.1, "{err}");
        assert!((yaw - 90.0).abs() < 2.0, "{yaw}");
        // a frame that is not global is refused
        let r = cmd_int(
            &mut v,
            MAV_CMD_DO_REPOSITION,
            [-1.0, 1.0, 0.0, f32::NAN],
            0,
            0,
            2.0,
            MavFrame::MAV_FRAME_LOCAL_NED,
        );
        assert_eq!(r, Some(MAV_RESULT_UNSUPPORTED));
    }

    #[test]
    fn change_speed_caps_the_horizontal_speed_of_a_reposition() {
        let mut v = vehicle();
        hover(&mut v);
        assert_eq!(
            cmd(
                &mut v,
                MAV_CMD_DO_CHANGE_SPEED,
                params(&[1.0, 1.2, -1.0]),
                255
            ),
            Some(MAV_RESULT_ACCEPTED)
        );
        // diagonal: the limit is a speed, not a per-axis bound
        reposition(&mut v, 15.0, 15.0);
        // the speed over each 1 s window (telemetry-like), after the first 2 s of acceleration
        let n = (1.0 / v.cl.control_dt) as usize;
        let mut speeds = Vec::new();
        for _ in 0..(12.0 / v.cl.control_dt) as usize {
            v.tick();
            v.out.clear();
            let s = v.cl.plant.state();
            speeds.push(s[6].hypot(s[7]));
        }
        let peak = speeds.iter().cloned().fold(0.0, f64::max);
        let windows: Vec<f64> = speeds[2 * n..]
            .chunks(n)
            .map(|w| w.iter().sum::<f64>() / w.len() as f64)
            .collect();
        let wmax = windows.iter().cloned().fold(0.0, f64::max);
        let wmin = windows.iter().cloned().fold(f64::INFINITY, f64::min);
        println!("1 s mean speeds {wmin:.3}..{wmax:.3} m/s; instantaneous peak {peak:.3} m/s");
        assert!(wmax < 1.2 * 1.1 && wmin > 1.2 * 0.9, "{windows:?}");
        assert!(peak < 1.2 * 1.15, "{peak}");
    }

    #[test]
    fn rtl_lands_at_the_closest_rally_point() {
        let mut v = vehicle();
        hover(&mut v);
        v.mission.items[2] = vec![MISSION_ITEM_INT_DATA {
            command: MAV_CMD_NAV_RALLY_POINT,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            x: latlon(&v, 8.0, 3.0).0,
            y: latlon(&v, 8.0, 3.0).1,
            z: 5.0,
            mission_type: MavMissionType::MAV_MISSION_TYPE_RALLY,
            ..MISSION_ITEM_INT_DATA::DEFAULT
        }];
        // fly near the rally point, then return
        reposition(&mut v, 10.0, 3.0);
        run(&mut v, 10.0);
        // the estimate of an RTL from here: 30 m return altitude, ~2 m to the rally point
        let est = match v.time_estimates() {
            MavMessage::TIME_ESTIMATE_TO_TARGET(e) => e,
            _ => unreachable!(),
        };
        println!("RTL estimate {} s, land {} s", est.safe_return, est.land);
        assert!(
            est.safe_return > 40 && est.safe_return < 70 && est.land == 4,
            "{est:?}"
        );
        assert_eq!(
            cmd(&mut v, MAV_CMD_NAV_RETURN_TO_LAUNCH, [0.0; 7], 255),
            Some(MAV_RESULT_ACCEPTED)
        );
        run(&mut v, 80.0);
        let p = v.ned_position();
        println!("landed at {p:?}");
        assert!(!v.flying);
        assert!((p[0] - 8.0).hypot(p[1] - 3.0) < 0.2, "{p:?}");
    }

    #[test]
    fn pause_and_continue_a_mission_and_set_home() {
        let mut v = vehicle();
        hover(&mut v);
        assert_eq!(
            cmd(&mut v, MAV_CMD_DO_PAUSE_CONTINUE, params(&[1.0]), 255),
            Some(MAV_RESULT_DENIED),
            "nothing to continue"
        );
        assert_eq!(
            cmd(&mut v, MAV_CMD_DO_SET_HOME, params(&[1.0]), 255),
            Some(MAV_RESULT_ACCEPTED)
        );
        let alt = v.pos()[2];
        assert!((v.nav.home[2] - alt).abs() < 1e-9);
        match v.home_position() {
            MavMessage::HOME_POSITION(h) => assert!((h.z + alt as f32).abs() < 1e-4),
            _ => unreachable!(),
        }
    }
}

#[cfg(test)]
mod command_tests {
    use super::super::test_util::*;
    use super::*;
    use MavCmd::*;
    use MavResult::*;

    fn yaw_ned_deg(v: &Vehicle) -> f64 {
        frames::yaw_enu_to_ned(v.cl.plant.state()[5]).to_degrees()
    }

    #[test]
    fn heading_altitude_loiter_and_home_commands() {
        let mut v = vehicle();
        // on the ground: the flight commands are refused
        for c in [
            MAV_CMD_CONDITION_YAW,
            MAV_CMD_DO_CHANGE_ALTITUDE,
            MAV_CMD_NAV_LOITER_UNLIM,
            MAV_CMD_DO_ORBIT,
        ] {
            assert_eq!(
                cmd(&mut v, c, params(&[10.0]), 255),
                Some(MAV_RESULT_DENIED),
                "{c:?}"
            );
        }
        arm_and_take_off(&mut v);
        run(&mut v, 8.0);
        // CONDITION_YAW absolute 45 deg (NED, from North), then relative −30 deg
        assert_eq!(
            cmd(
                &mut v,
                MAV_CMD_CONDITION_YAW,
                params(&[45.0, 20.0, 0.0, 0.0]),
                255
            ),
            Some(MAV_RESULT_ACCEPTED)
        );
        run(&mut v, 8.0);
        assert!((yaw_ned_deg(&v) - 45.0).abs() < 1.0, "{}", yaw_ned_deg(&v));
        cmd(
            &mut v,
            MAV_CMD_CONDITION_YAW,
            params(&[30.0, 0.0, -1.0, 1.0]),
            255,
        );
        run(&mut v, 6.0);
        assert!((yaw_ned_deg(&v) - 15.0).abs() < 1.0, "{}", yaw_ned_deg(&v));
        // DO_CHANGE_ALTITUDE relative to home (MAV_FRAME_GLOBAL_RELATIVE_ALT = 3)
        assert_eq!(
            cmd(&mut v, MAV_CMD_DO_CHANGE_ALTITUDE, params(&[4.0, 3.0]), 255),
            Some(MAV_RESULT_ACCEPTED)
        );
        run(&mut v, 6.0);
        assert!((v.pos()[2] - 4.0).abs() < 0.05, "{:?}", v.pos());
        // a region of interest 10 m east: the vehicle turns to face it (NED yaw 90 deg)
        let (lat, lon, _) =
            v.cfg
                .home
                .ned_to_global([v.ned_position()[0], v.ned_position()[1] + 10.0, 0.0]);
        assert_eq!(
            cmd(
                &mut v,
                MAV_CMD_DO_SET_ROI_LOCATION,
                params(&[0.0, 0.0, 0.0, 0.0, lat as f32, lon as f32, 500.0]),
                255
            ),
            Some(MAV_RESULT_ACCEPTED)
        );
        run(&mut v, 8.0);
        assert!((yaw_ned_deg(&v) - 90.0).abs() < 2.0, "{}", yaw_ned_deg(&v));
        assert_eq!(
            cmd(&mut v, MAV_CMD_DO_SET_ROI_NONE, params(&[]), 255),
            Some(MAV_RESULT_ACCEPTED)
        );
        assert!(v.nav.roi.is_none());
        // NAV_LOITER_UNLIM at a position 3 m north (COMMAND_LONG: degrees, AMSL)
        let ned = v.ned_position();
        let (lat, lon, _) = v.cfg.home.ned_to_global([ned[0] + 3.0, ned[1], 0.0]);
        let amsl = (v.cfg.home.alt_m + 4.0) as f32;
        assert_eq!(
            cmd(
                &mut v,
                MAV_CMD_NAV_LOITER_UNLIM,
                params(&[0.0, 0.0, 0.0, 0.0, lat as f32, lon as f32, amsl]),
                255
            ),
            Some(MAV_RESULT_ACCEPTED)
        );
        run(&mut v, 8.0);
        let p = v.ned_position();
        // f32 degrees carry ~0.5 m of latitude: the COMMAND_LONG form is coarse, as in MAVLink
        assert!(
            (p[0] - ned[0] - 3.0).abs() < 0.6 && v.mode == Mode::Hold,
            "{p:?}"
        );
        // GET_HOME_POSITION: ACK, then HOME_POSITION
        v.out.clear();
        assert_eq!(
            cmd(&mut v, MAV_CMD_GET_HOME_POSITION, params(&[]), 255),
            Some(MAV_RESULT_ACCEPTED)
        );
        assert!(sent(&v).any(|m| matches!(m, MavMessage::HOME_POSITION(_))));
        // DO_SET_HOME at given coordinates needs all three
        assert_eq!(
            cmd(
                &mut v,
                MAV_CMD_DO_SET_HOME,
                params(&[0.0, 0.0, 0.0, 0.0, f32::NAN, 8.5, 490.0]),
                255
            ),
            Some(MAV_RESULT_DENIED)
        );
        // DO_PAUSE_CONTINUE outside a mission: pause holds, continue has nothing to resume
        assert_eq!(
            cmd(&mut v, MAV_CMD_DO_PAUSE_CONTINUE, params(&[0.0]), 255),
            Some(MAV_RESULT_ACCEPTED)
        );
        assert_eq!(v.mode, Mode::Hold);
        // DO_CHANGE_SPEED is always accepted (PX4); −1 returns to the default
        assert_eq!(
            cmd(&mut v, MAV_CMD_DO_CHANGE_SPEED, params(&[1.0, -1.0]), 255),
            Some(MAV_RESULT_ACCEPTED)
        );
        assert!(v.nav.cruise.is_none());
        // an orbit with a radius outside [1, 1000] m is refused
        assert_eq!(
            cmd(
                &mut v,
                MAV_CMD_DO_ORBIT,
                params(&[0.5, 1.0, 0.0, 0.0, f32::NAN, f32::NAN, f32::NAN]),
                255
            ),
            Some(MAV_RESULT_DENIED)
        );
    }

    #[test]
    fn a_fence_uploaded_around_the_vehicle_elsewhere_triggers_gf_action() {
        let mut v = vehicle();
        arm_and_take_off(&mut v);
        run(&mut v, 8.0);
        // a circle inclusion 50 m away: the vehicle is outside it
        let (lat, lon, _) = v.cfg.home.ned_to_global([50.0, 0.0, 0.0]);
        let circle = MISSION_ITEM_INT_DATA {
            command: MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
            param1: 5.0,
            frame: MavFrame::MAV_FRAME_GLOBAL_INT,
            x: (lat * 1e7).round() as i32,
            y: (lon * 1e7).round() as i32,
            mission_type: MavMissionType::MAV_MISSION_TYPE_FENCE,
            ..MISSION_ITEM_INT_DATA::DEFAULT
        };
        v.geofence = v.parse_fence(&[circle]).unwrap();
        v.params.set_own("GF_ACTION", 5.0);
        run(&mut v, 0.1);
        assert_eq!(v.mode, Mode::Land, "GF_ACTION 5 lands");
        assert!(v.fence_breached);
    }

    #[test]
    fn set_position_target_global_int_flies_offboard() {
        let mut v = vehicle();
        arm_and_take_off(&mut v);
        run(&mut v, 8.0);
        let (lat, lon, _) = v.cfg.home.ned_to_global([2.0, -1.0, 0.0]);
        let sp = MavMessage::SET_POSITION_TARGET_GLOBAL_INT(SET_POSITION_TARGET_GLOBAL_INT_DATA {
            lat_int: (lat * 1e7).round() as i32,
            lon_int: (lon * 1e7).round() as i32,
            alt: 3.0,
            coordinate_frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            type_mask: PositionTargetTypemask::from_bits_truncate(0b110111111000),
            target_system: 1,
            ..SET_POSITION_TARGET_GLOBAL_INT_DATA::DEFAULT
        });
        v.handle(inbound(sp.clone(), 255));
        assert_eq!(
            cmd(&mut v, MAV_CMD_DO_SET_MODE, OFFBOARD, 255),
            Some(MAV_RESULT_ACCEPTED)
        );
        for _ in 0..80 {
            v.handle(inbound(sp.clone(), 255));
            run(&mut v, 0.1);
        }
        let p = v.ned_position();
        let err = ((p[0] - 2.0).powi(2) + (p[1] + 1.0).powi(2) + (p[2] + 3.0).powi(2)).sqrt();
        assert!(err < 0.05, "{p:?}");
    }
}

#[cfg(test)]
mod long_flights {
    use super::super::test_util::*;
    use super::*;
    use MavCmd::*;
    use MavResult::*;

    /// One flight through the navigator's commands one after the other, far
    /// from home: orbit, a 120 m reposition that ends the orbit, a heading, a
    /// region of interest, a speed change, a pause, then RTL home.
    #[test]
    fn a_long_flight_through_every_navigator_command_lands_home() {
        let mut v = vehicle();
        hover(&mut v);
        let ok = Some(MAV_RESULT_ACCEPTED);
        assert_eq!(
            cmd(
                &mut v,
                MAV_CMD_DO_ORBIT,
                [5.0, 2.0, 0.0, 0.0, f32::NAN, f32::NAN, f32::NAN],
                255
            ),
            ok
        );
        run(&mut v, 40.0);
        assert_eq!(v.mode, Mode::Orbit);
        assert_eq!(reposition(&mut v, 120.0, -40.0), ok);
        assert_eq!(v.mode, Mode::Hold);
        run(&mut v, 70.0);
        let p = v.ned_position();
        assert!((p[0] - 120.0).hypot(p[1] + 40.0) < 0.2, "{p:?}");
        assert_eq!(
            cmd(&mut v, MAV_CMD_CONDITION_YAW, params(&[200.0, 30.0]), 255),
            ok
        );
        run(&mut v, 12.0);
        let (lat, lon, _) = v.cfg.home.ned_to_global([0.0, 0.0, 0.0]);
        assert_eq!(
            cmd(
                &mut v,
                MAV_CMD_DO_SET_ROI_LOCATION,
                params(&[0.0, 0.0, 0.0, 0.0, lat as f32, lon as f32, 488.0]),
                255
            ),
            ok
        );
        assert_eq!(
            cmd(&mut v, MAV_CMD_DO_CHANGE_SPEED, params(&[1.0, 2.0]), 255),
            ok
        );
        assert_eq!(
            cmd(&mut v, MAV_CMD_DO_PAUSE_CONTINUE, params(&[0.0]), 255),
            ok
        );
        assert_eq!(
            cmd(&mut v, MAV_CMD_NAV_RETURN_TO_LAUNCH, params(&[]), 255),
            ok
        );
        run(&mut v, 160.0);
        let p = v.ned_position();
        println!("landed at {p:?} after {:.0} s", v.t());
        assert!(!v.flying && !v.crashed, "{:?}", v.mode);
        assert!(p[0].hypot(p[1]) < 0.2 && p[2].abs() < 0.02, "{p:?}");
    }
}

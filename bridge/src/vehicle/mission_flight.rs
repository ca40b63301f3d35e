//! Flying the mission, item by item, as PX4's navigator does for a multicopter:
//! NAV_TAKEOFF, NAV_WAYPOINT (param1 hold time [s], param2 acceptance radius
//! [m], param4 yaw [deg]), NAV_LOITER_UNLIM, NAV_LOITER_TIME (param1 [s]),
//! NAV_LAND, NAV_RETURN_TO_LAUNCH, NAV_DELAY and CONDITION_DELAY (param1 [s]),
//! DO_JUMP (param1 target item, param2 repeats, −1 for ever), DO_CHANGE_SPEED,
//! DO_SET_ROI_LOCATION / DO_SET_ROI_NONE, and DO_LAND_START as a marker; the
//! mission-level commands DO_LAND_START and DO_SET_MISSION_CURRENT.

use mavlink::dialects::common::*;

use super::{dist, hold, Mode, RtlPhase, Vehicle};
use crate::frames;
use crate::prefilter::AxisTarget;

impl Vehicle {
    pub(super) fn item_reached(&mut self) {
        let seq = self.mission_seq as u16;
        self.send(
            None,
            MavMessage::MISSION_ITEM_REACHED(MISSION_ITEM_REACHED_DATA { seq }),
        );
        self.log(&format!("mission item {seq} reached"));
        self.advance_item(self.mission_seq + 1);
    }

    /// Make item `next` current (the end of the list finishes the mission).
    fn advance_item(&mut self, next: usize) {
        let finished = self.mission_seq;
        self.mission_seq = next;
        self.mission.land_started = false;
        self.mission.hold_until = None;
        let n = self.mission.items[0].len();
        if self.mission_seq >= n {
            self.mission_seq = n - 1;
            self.mission.done = true;
            // PX4 loiters at the last waypoint, which the vehicle reached within
            // the acceptance radius: not where the smoothed set-point has got to
            use MavCmd::*;
            let flown_to = matches!(
                self.mission.items[0].get(finished).map(|i| i.command),
                Some(
                    MAV_CMD_NAV_TAKEOFF
                        | MAV_CMD_NAV_WAYPOINT
                        | MAV_CMD_NAV_LOITER_UNLIM
                        | MAV_CMD_NAV_LOITER_TIME
                )
            );
            if !flown_to {
                self.hold_pos = self.pf.sp.pos;
            }
            // a mission that ends in a return item returns (the item sets RTL
            // next); any other ends in a hold
            let returns = matches!(
                self.mission.items[0].get(finished).map(|i| i.command),
                Some(MAV_CMD_NAV_RETURN_TO_LAUNCH)
            );
            self.text(
                MavSeverity::MAV_SEVERITY_INFO,
                if returns {
                    "Mission finished, returning"
                } else {
                    "Mission finished, holding"
                },
            );
        }
        let mc = self.mission_current();
        self.send(None, mc);
    }

    /// True once the current item has waited `seconds` (from the first call).
    fn waited(&mut self, seconds: f64) -> bool {
        let now = self.t();
        let until = *self
            .mission
            .hold_until
            .get_or_insert(now + seconds.max(0.0));
        now >= until
    }

    /// Mission target for this tick; advances items.
    pub(super) fn mission_target(&mut self) -> [AxisTarget; 3] {
        use MavCmd::*;
        if self.mission.done || self.mission.items[0].is_empty() {
            return hold(self.hold_pos);
        }
        let it = self.mission.items[0][self.mission_seq].clone();
        let here = self.pos();
        let rad = if it.command == MAV_CMD_NAV_WAYPOINT && it.param2 > 0.0 {
            it.param2 as f64
        } else {
            self.params.get("NAV_ACC_RAD")
        };
        match it.command {
            MAV_CMD_NAV_TAKEOFF
            | MAV_CMD_NAV_WAYPOINT
            | MAV_CMD_NAV_LOITER_UNLIM
            | MAV_CMD_NAV_LOITER_TIME => {
                let mut p = self.item_position(&it).unwrap_or(here);
                if it.command == MAV_CMD_NAV_TAKEOFF {
                    p[0] = self.pf.sp.pos[0];
                    p[1] = self.pf.sp.pos[1];
                }
                if it.command == MAV_CMD_NAV_WAYPOINT && it.param4.is_finite() {
                    self.nav.yaw = Some(frames::yaw_ned_to_enu((it.param4 as f64).to_radians()));
                }
                if dist(p, here) < rad || self.mission.hold_until.is_some() {
                    let wait = match it.command {
                        MAV_CMD_NAV_WAYPOINT | MAV_CMD_NAV_LOITER_TIME => it.param1 as f64,
                        MAV_CMD_NAV_LOITER_UNLIM => f64::INFINITY,
                        _ => 0.0,
                    };
                    self.hold_pos = p;
                    if self.waited(if wait.is_nan() { 0.0 } else { wait }) {
                        self.item_reached();
                    }
                }
                hold(p)
            }
            MAV_CMD_NAV_LAND => {
                let p = self.item_position(&it).unwrap_or(here);
                let dxy = ((p[0] - here[0]).powi(2) + (p[1] - here[1]).powi(2)).sqrt();
                if dxy < rad.min(0.5) || self.mission.land_started {
                    self.mission.land_started = true;
                    self.land_xy = [p[0], p[1]];
                    self.descend_at([p[0], p[1]])
                } else {
                    hold([p[0], p[1], self.pf.sp.pos[2].max(here[2])])
                }
            }
            MAV_CMD_NAV_RETURN_TO_LAUNCH => {
                self.item_reached();
                self.rtl_phase = RtlPhase::Climb;
                self.choose_rtl_destination();
                self.set_mode(Mode::Rtl);
                hold(self.pf.sp.pos)
            }
            MAV_CMD_NAV_DELAY | MAV_CMD_CONDITION_DELAY => {
                if self.waited(it.param1 as f64) {
                    self.item_reached();
                }
                hold(self.hold_pos)
            }
            MAV_CMD_DO_JUMP => {
                let target = it.param1 as usize;
                let repeat = it.param2 as i64;
                let seq = self.mission_seq;
                let done = self
                    .mission
                    .jumps
                    .iter()
                    .find(|j| j.0 == seq)
                    .map_or(0, |j| j.1);
                if it.param1 >= 0.0
                    && target < self.mission.items[0].len()
                    && (repeat < 0 || (done as i64) < repeat)
                {
                    match self.mission.jumps.iter_mut().find(|j| j.0 == seq) {
                        Some(j) => j.1 += 1,
                        None => self.mission.jumps.push((seq, 1)),
                    }
                    self.advance_item(target);
                } else {
                    self.item_reached();
                }
                hold(self.hold_pos)
            }
            MAV_CMD_DO_CHANGE_SPEED => {
                self.nav.cruise = (it.param2 > 0.0).then_some(it.param2 as f64);
                self.item_reached();
                hold(self.hold_pos)
            }
            MAV_CMD_DO_SET_ROI_LOCATION => {
                self.nav.roi = self.item_local(&it);
                self.item_reached();
                hold(self.hold_pos)
            }
            MAV_CMD_DO_SET_ROI_NONE => {
                self.nav.roi = None;
                self.item_reached();
                hold(self.hold_pos)
            }
            _ => {
                // DO_LAND_START (a marker) and other items: nothing to fly
                self.item_reached();
                hold(self.pf.sp.pos)
            }
        }
    }

    /// DO_LAND_START: continue the mission from its DO_LAND_START item
    /// (PX4: CANCELLED when the mission has none).
    pub(super) fn land_start(&mut self) -> MavResult {
        let Some(k) = self.mission.items[0]
            .iter()
            .position(|i| i.command == MavCmd::MAV_CMD_DO_LAND_START)
        else {
            return MavResult::MAV_RESULT_CANCELLED;
        };
        if !self.flying {
            return MavResult::MAV_RESULT_DENIED;
        }
        self.mission.done = false;
        self.mission.hold_until = None;
        self.mission_seq = k;
        let m = Mode::Mission.custom_mode();
        self.request_mode((m >> 16) & 0xff, (m >> 24) & 0xff)
    }

    /// DO_SET_MISSION_CURRENT: param1 the item (−1 keeps it), param2 1 resets the
    /// DO_JUMP counters.
    pub(super) fn set_mission_current(&mut self, seq: f32, reset_jumps: f32) -> MavResult {
        let n = self.mission.items[0].len();
        if !seq.is_finite() || seq < -1.0 || (seq >= 0.0 && seq as usize >= n) {
            return MavResult::MAV_RESULT_FAILED;
        }
        if reset_jumps == 1.0 {
            self.mission.jumps.clear();
        }
        if seq >= 0.0 {
            self.mission_seq = seq as usize;
            self.mission.done = false;
            self.mission.hold_until = None;
            let mc = self.mission_current();
            self.send(None, mc);
        }
        MavResult::MAV_RESULT_ACCEPTED
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;

    fn item(command: MavCmd, north: f64, east: f64, up: f32, p: [f32; 4]) -> MISSION_ITEM_INT_DATA {
        MISSION_ITEM_INT_DATA {
            command,
            x: (north * 1e4) as i32,
            y: (east * 1e4) as i32,
            z: -up,
            param1: p[0],
            param2: p[1],
            param3: p[2],
            param4: p[3],
            frame: MavFrame::MAV_FRAME_LOCAL_NED,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            autocontinue: 1,
            ..MISSION_ITEM_INT_DATA::DEFAULT
        }
    }

    #[test]
    fn hold_time_jump_delay_and_land_start() {
        use MavCmd::*;
        let mut v = vehicle();
        let items = vec![
            item(MAV_CMD_NAV_TAKEOFF, 0.0, 0.0, 2.0, [0.0; 4]),
            // hold 3 s at the waypoint, facing East (NED yaw 90 deg)
            item(MAV_CMD_NAV_WAYPOINT, 2.0, 0.0, 2.0, [3.0, 0.0, 0.0, 90.0]),
            item(MAV_CMD_NAV_WAYPOINT, 2.0, 2.0, 2.0, [0.0; 4]),
            // back to item 1 once
            item(MAV_CMD_DO_JUMP, 0.0, 0.0, 0.0, [1.0, 1.0, 0.0, 0.0]),
            item(MAV_CMD_NAV_DELAY, 0.0, 0.0, 0.0, [2.0, -1.0, -1.0, -1.0]),
            item(MAV_CMD_DO_LAND_START, 0.0, 0.0, 0.0, [0.0; 4]),
            item(MAV_CMD_NAV_LAND, 0.0, 2.0, 0.0, [0.0; 4]),
        ];
        v.mission.items[0] = items;
        cmd(&mut v, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM, 255);
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_MISSION_START, [0.0; 7], 255),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
        let mut reached = Vec::new();
        let mut first_at_1 = None;
        for k in 0..(60.0 / v.cl.control_dt) as usize {
            v.tick();
            for m in sent(&v) {
                if let MavMessage::MISSION_ITEM_REACHED(r) = m {
                    reached.push(r.seq);
                    if r.seq == 0 {
                        first_at_1 = Some(k);
                    }
                }
            }
            v.out.clear();
            if !v.flying && v.mission.done {
                break;
            }
        }
        println!("reached {reached:?}");
        // the jump taken is not "reached"; once its repeats are done it is
        assert_eq!(reached, [0, 1, 2, 1, 2, 3, 4, 5, 6]);
        assert!(first_at_1.is_some());
        let p = v.ned_position();
        assert!(
            p[0].abs() < 0.1 && (p[1] - 2.0).abs() < 0.1 && p[2].abs() < 0.02,
            "{p:?}"
        );
        // DO_LAND_START on a mission without one is cancelled
        v.mission.items[0].retain(|i| i.command != MAV_CMD_DO_LAND_START);
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_DO_LAND_START, [0.0; 7], 255),
            Some(MavResult::MAV_RESULT_CANCELLED)
        );
        assert_eq!(
            cmd(
                &mut v,
                MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT,
                [2.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                255
            ),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
        assert_eq!(v.mission_seq, 2);
        assert_eq!(
            cmd(
                &mut v,
                MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT,
                [99.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                255
            ),
            Some(MavResult::MAV_RESULT_FAILED)
        );
    }
}

//! The MAVLink mission protocol: upload with retries, download, clear, set
//! current, for the mission, fence and rally lists kept apart. Flying the
//! mission is `mission_flight.rs`.

use mavlink::dialects::common::*;

use super::{Mode, Vehicle};
use crate::codec::inc;
use crate::frames;

/// Largest list an upload may announce.
const MAX_ITEMS: u16 = 1000;
/// Re-request an item after this long without an answer [s], at most `UPLOAD_RETRIES` times.
const UPLOAD_RETRY_S: f64 = 0.25;
const UPLOAD_RETRIES: u32 = 5;

#[derive(Clone, Debug)]
struct Upload {
    link: usize,
    from: (u8, u8),
    mission_type: MavMissionType,
    count: u16,
    items: Vec<MISSION_ITEM_INT_DATA>,
    last_request: f64,
    retries: u32,
}

/// The stored lists and the progress through the mission.
#[derive(Clone, Debug, Default)]
pub(super) struct Missions {
    /// Mission, fence and rally items.
    pub(super) items: [Vec<MISSION_ITEM_INT_DATA>; 3],
    upload: Option<Upload>,
    pub(super) done: bool,
    pub(super) land_started: bool,
    /// Until when the current item holds (waypoint hold time, loiter time, delay).
    pub(super) hold_until: Option<f64>,
    /// DO_JUMP repeats done, by the jump item's index.
    pub(super) jumps: Vec<(usize, u32)>,
}

impl Missions {
    /// After a reboot: the lists stay, the progress through them does not.
    pub(super) fn restart(&mut self) {
        self.upload = None;
        self.done = false;
        self.land_started = false;
        self.hold_until = None;
        self.jumps.clear();
    }
}

fn list_index(t: MavMissionType) -> Option<usize> {
    match t {
        MavMissionType::MAV_MISSION_TYPE_MISSION => Some(0),
        MavMissionType::MAV_MISSION_TYPE_FENCE => Some(1),
        MavMissionType::MAV_MISSION_TYPE_RALLY => Some(2),
        _ => None,
    }
}

impl Vehicle {
    /// The MISSION_* messages (the dispatch sends only these).
    pub(super) fn on_mission(&mut self, link: usize, from: (u8, u8), msg: MavMessage) {
        match msg {
            MavMessage::MISSION_COUNT(c) => self.mission_count(link, from, &c),
            MavMessage::MISSION_ITEM_INT(it) => self.mission_item(link, from, it),
            // the float form (deprecated, still sent by older tools; PX4 takes both)
            MavMessage::MISSION_ITEM(it) => self.mission_item(link, from, item_int(&it)),
            MavMessage::MISSION_REQUEST_LIST(r) => {
                let n = self.mission_list(r.mission_type).len() as u16;
                self.send(
                    Some(link),
                    MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
                        count: n,
                        target_system: from.0,
                        target_component: from.1,
                        mission_type: r.mission_type,
                        opaque_id: 0,
                    }),
                );
            }
            MavMessage::MISSION_REQUEST_INT(r) => {
                self.mission_send_item(link, from, r.seq, r.mission_type)
            }
            MavMessage::MISSION_REQUEST(r) => {
                self.mission_send_item(link, from, r.seq, r.mission_type)
            }
            MavMessage::MISSION_CLEAR_ALL(c) => {
                self.clear_lists(c.mission_type);
                self.mission_ack(
                    link,
                    from,
                    c.mission_type,
                    MavMissionResult::MAV_MISSION_ACCEPTED,
                );
            }
            MavMessage::MISSION_SET_CURRENT(s)
                if (s.seq as usize) < self.mission.items[0].len() =>
            {
                self.mission_seq = s.seq as usize;
                self.mission.done = false;
                let mc = self.mission_current();
                self.send(None, mc);
            }
            MavMessage::MISSION_SET_CURRENT(s) => {
                // past the end: the current item stays, and the sender is told
                // (PX4's "seq out of bounds")
                let n = self.mission.items[0].len();
                self.text(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    &format!("Mission set current refused: item {} of {n}", s.seq),
                );
                let mc = self.mission_current();
                self.send(None, mc);
            }
            _ => {} // MISSION_ACK: nothing to do
        }
    }

    fn mission_list(&self, t: MavMissionType) -> &[MISSION_ITEM_INT_DATA] {
        match list_index(t) {
            Some(i) => &self.mission.items[i],
            None => &[],
        }
    }

    fn mission_list_mut(&mut self, t: MavMissionType) -> Option<&mut Vec<MISSION_ITEM_INT_DATA>> {
        list_index(t).map(|i| &mut self.mission.items[i])
    }

    fn mission_ack(&mut self, link: usize, from: (u8, u8), t: MavMissionType, r: MavMissionResult) {
        self.send(
            Some(link),
            MavMessage::MISSION_ACK(MISSION_ACK_DATA {
                target_system: from.0,
                target_component: from.1,
                mavtype: r,
                mission_type: t,
                opaque_id: 0,
            }),
        );
    }

    fn request_item(&mut self, link: usize, from: (u8, u8), seq: u16, t: MavMissionType) {
        self.send(
            Some(link),
            MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                seq,
                target_system: from.0,
                target_component: from.1,
                mission_type: t,
            }),
        );
    }

    fn mission_count(&mut self, link: usize, from: (u8, u8), c: &MISSION_COUNT_DATA) {
        use MavMissionResult::*;
        let t = c.mission_type;
        if self.mission_list_mut(t).is_none() {
            return self.mission_ack(link, from, t, MAV_MISSION_UNSUPPORTED);
        }
        // an upload is taken in any state, in flight too (PX4's mission manager);
        // a count of 0 is an empty list, i.e. a clear (PX4: "COUNT 0: CLEAR MISSION")
        if c.count == 0 {
            self.mission.upload = None;
            self.clear_lists(t);
            return self.mission_ack(link, from, t, MAV_MISSION_ACCEPTED);
        }
        if c.count > MAX_ITEMS {
            return self.mission_ack(link, from, t, MAV_MISSION_NO_SPACE);
        }
        self.mission.upload = Some(Upload {
            link,
            from,
            mission_type: t,
            count: c.count,
            items: Vec::with_capacity(c.count as usize),
            last_request: self.t(),
            retries: 0,
        });
        self.request_item(link, from, 0, t);
    }

    fn mission_item(&mut self, link: usize, from: (u8, u8), it: MISSION_ITEM_INT_DATA) {
        let now = self.t();
        let Some(up) = self.mission.upload.as_mut() else {
            return;
        };
        if up.mission_type != it.mission_type || up.from != from {
            return;
        }
        let expected = up.items.len() as u16;
        if it.seq != expected {
            // duplicate or out of order: ask again for the one we need
            let t = up.mission_type;
            up.last_request = now;
            return self.request_item(link, from, expected, t);
        }
        if !(it.param1.is_finite() || it.param1.is_nan()) || !it.z.is_finite() {
            let t = up.mission_type;
            self.mission.upload = None;
            inc(&self.counters.rejected_values);
            return self.mission_ack(link, from, t, MavMissionResult::MAV_MISSION_INVALID);
        }
        up.items.push(it);
        up.last_request = now;
        up.retries = 0;
        if up.items.len() < up.count as usize {
            let (n, t) = (up.items.len() as u16, up.mission_type);
            return self.request_item(link, from, n, t);
        }
        let up = self.mission.upload.take().expect("upload in progress");
        if up.mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION {
            let n = up.items.len();
            if let Some((result, why)) = up.items.iter().find_map(|i| self.item_problem(i, n)) {
                inc(&self.counters.rejected_values);
                self.text(
                    MavSeverity::MAV_SEVERITY_ERROR,
                    &format!("Mission refused: {why}"),
                );
                return self.mission_ack(link, from, up.mission_type, result);
            }
        }
        // geofence check of the navigation items
        if up.mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION {
            for item in &up.items {
                if let Some(p) = self.item_position(item) {
                    if !self.in_fence(p) {
                        self.fence_reject();
                        return self.mission_ack(
                            link,
                            from,
                            up.mission_type,
                            MavMissionResult::MAV_MISSION_DENIED,
                        );
                    }
                }
            }
        }
        if up.mission_type == MavMissionType::MAV_MISSION_TYPE_FENCE {
            match self.parse_fence(&up.items) {
                Ok(g) => self.geofence = g,
                Err(why) => {
                    inc(&self.counters.rejected_values);
                    self.text(
                        MavSeverity::MAV_SEVERITY_ERROR,
                        &format!("Fence refused: {why}"),
                    );
                    return self.mission_ack(
                        link,
                        from,
                        up.mission_type,
                        MavMissionResult::MAV_MISSION_INVALID,
                    );
                }
            }
        }
        if let Some(l) = self.mission_list_mut(up.mission_type) {
            *l = up.items;
        }
        self.mission_ack(
            link,
            from,
            up.mission_type,
            MavMissionResult::MAV_MISSION_ACCEPTED,
        );
        let what = match up.mission_type {
            MavMissionType::MAV_MISSION_TYPE_FENCE => "Geofence",
            MavMissionType::MAV_MISSION_TYPE_RALLY => "Rally points",
            _ => "Mission",
        };
        self.text(
            MavSeverity::MAV_SEVERITY_INFO,
            &format!("{what} uploaded: {} items", up.count),
        );
        if up.mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION {
            self.mission_replaced();
        }
    }

    /// A new mission list is stored (the old one is kept until then: an upload
    /// that fails or is cancelled changes nothing). Its current item is the one
    /// the upload flagged `current` (PX4's mission manager), else the first: the
    /// progress through the old list (hold, DO_JUMP counts, landing) is dropped.
    /// Flying a mission, the vehicle takes up the new one at once, as PX4's
    /// navigator does when its mission changes (MissionBase::onMissionUpdate).
    fn mission_replaced(&mut self) {
        let items = &self.mission.items[0];
        self.mission_seq = items.iter().position(|i| i.current != 0).unwrap_or(0);
        let upload = self.mission.upload.take();
        self.mission.restart();
        self.mission.upload = upload;
        if self.mode == Mode::Mission && self.flying && !self.mission.items[0].is_empty() {
            self.text(
                MavSeverity::MAV_SEVERITY_INFO,
                &format!("Mission changed: flying it from item {}", self.mission_seq),
            );
        }
        let mc = self.mission_current();
        self.send(None, mc);
    }

    /// MISSION_CLEAR_ALL (or a count of 0) for one list or all. A mission
    /// removed while it is flown leaves the vehicle loitering where it is, as
    /// PX4's navigator does without a valid mission in the air
    /// (MissionBase::update_mission, "No valid mission available, loitering").
    fn clear_lists(&mut self, t: MavMissionType) {
        match t {
            MavMissionType::MAV_MISSION_TYPE_ALL => {
                self.mission.items.iter_mut().for_each(|m| m.clear())
            }
            t => {
                if let Some(l) = self.mission_list_mut(t) {
                    l.clear()
                }
            }
        }
        if self.mission.items[1].is_empty() {
            self.geofence = Default::default();
        }
        if !matches!(
            t,
            MavMissionType::MAV_MISSION_TYPE_ALL | MavMissionType::MAV_MISSION_TYPE_MISSION
        ) {
            return;
        }
        self.mission_replaced();
        if self.mode == Mode::Mission && self.flying {
            self.text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "No valid mission available, loitering",
            );
            self.hold_pos = self.pos();
            self.nav.yaw = None;
            self.set_mode(Mode::Hold);
        }
    }

    /// Called every period: re-request a lost item, give up after the retries.
    pub(super) fn upload_timeouts(&mut self) {
        let now = self.t();
        let Some(up) = self.mission.upload.as_mut() else {
            return;
        };
        if now - up.last_request > UPLOAD_RETRY_S {
            up.retries += 1;
            up.last_request = now;
            let (link, from, n, t, r) = (
                up.link,
                up.from,
                up.items.len() as u16,
                up.mission_type,
                up.retries,
            );
            if r > UPLOAD_RETRIES {
                self.mission.upload = None;
                self.mission_ack(
                    link,
                    from,
                    t,
                    MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
                );
            } else {
                self.request_item(link, from, n, t);
            }
        }
    }

    fn mission_send_item(&mut self, link: usize, from: (u8, u8), seq: u16, t: MavMissionType) {
        let list = self.mission_list(t);
        if let Some(item) = list.get(seq as usize) {
            let mut item = item.clone();
            item.target_system = from.0;
            item.target_component = from.1;
            item.current = u8::from(
                t == MavMissionType::MAV_MISSION_TYPE_MISSION && seq as usize == self.mission_seq,
            );
            self.send(Some(link), MavMessage::MISSION_ITEM_INT(item));
        } else {
            self.mission_ack(
                link,
                from,
                t,
                MavMissionResult::MAV_MISSION_INVALID_SEQUENCE,
            );
        }
    }

    pub(super) fn mission_start(&mut self, first: f32) -> MavResult {
        let n = self.mission.items[0].len();
        if n == 0 || !self.armed {
            let why = if n == 0 {
                "no mission uploaded"
            } else {
                "not armed"
            };
            self.text(
                MavSeverity::MAV_SEVERITY_WARNING,
                &format!("Mission start denied: {why}"),
            );
            return MavResult::MAV_RESULT_DENIED;
        }
        if first.is_finite() && first >= 0.0 && (first as usize) < n {
            self.mission_seq = first as usize;
        }
        let main_sub = Mode::Mission.custom_mode();
        self.request_mode((main_sub >> 16) & 0xff, (main_sub >> 24) & 0xff)
    }

    /// Why an item cannot be flown, refusing the upload as PX4's
    /// mission feasibility check does: a frame whose coordinates we do not read
    /// (it was stored, and its waypoint then counted as reached at once), or a
    /// position below the ground (the vehicle flew into it and stayed there with
    /// its rotors saturated).
    /// A DO_JUMP to an item the mission does not have (it was skipped in flight)
    /// is refused too.
    fn item_problem(
        &self,
        it: &MISSION_ITEM_INT_DATA,
        n: usize,
    ) -> Option<(MavMissionResult, String)> {
        if it.command == MavCmd::MAV_CMD_DO_JUMP {
            let target = it.param1;
            return (!(target >= 0.0 && (target as usize) < n)).then(|| {
                (
                    MavMissionResult::MAV_MISSION_INVALID_PARAM1,
                    format!("item {}: DO_JUMP to {target} of {n}", it.seq),
                )
            });
        }
        if !is_nav(it.command) {
            return None;
        }
        let Some(p) = self.item_local(it) else {
            return Some((
                MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME,
                format!("item {}: frame {} not supported", it.seq, it.frame as u8),
            ));
        };
        // a landing's altitude is not flown to: it descends to the ground
        if it.command == MavCmd::MAV_CMD_NAV_LAND {
            return None;
        }
        let z = self.item_position(it).map_or(p[2], |q| q[2]);
        (!z.is_finite() || z < 0.0).then(|| {
            (
                MavMissionResult::MAV_MISSION_DENIED,
                format!("item {}: {:.1} m below ground", it.seq, z),
            )
        })
    }

    /// Position (ENU) of a navigation item, None for items without one.
    pub(super) fn item_position(&self, it: &MISSION_ITEM_INT_DATA) -> Option<[f64; 3]> {
        if !is_nav(it.command) {
            return None;
        }
        let enu = self.item_local(it)?;
        let global = !matches!(it.frame, MavFrame::MAV_FRAME_LOCAL_NED);
        // lat/lon 0 on take-off/land: "here"
        if it.x == 0 && it.y == 0 && global {
            let here = self.pos();
            return Some([here[0], here[1], enu[2]]);
        }
        Some(enu)
    }

    /// An item's coordinates in the local ENU frame (global frames from the
    /// origin, relative altitudes from home; LOCAL_NED x/y in 1e-4 m), None for
    /// a frame we do not read.
    pub(super) fn item_local(&self, it: &MISSION_ITEM_INT_DATA) -> Option<[f64; 3]> {
        use MavFrame::*;
        let o = self.cfg.home;
        let (lat, lon) = (it.x as f64 * 1e-7, it.y as f64 * 1e-7);
        Some(match it.frame {
            MAV_FRAME_GLOBAL | MAV_FRAME_GLOBAL_INT => {
                frames::ned_to_enu(o.global_to_ned(lat, lon, it.z as f64))
            }
            MAV_FRAME_GLOBAL_RELATIVE_ALT | MAV_FRAME_GLOBAL_RELATIVE_ALT_INT => {
                let home_amsl = o.alt_m + self.nav.home[2];
                frames::ned_to_enu(o.global_to_ned(lat, lon, home_amsl + it.z as f64))
            }
            MAV_FRAME_LOCAL_NED => {
                frames::ned_to_enu([it.x as f64 * 1e-4, it.y as f64 * 1e-4, it.z as f64])
            }
            _ => return None,
        })
    }

    pub(super) fn mission_current(&self) -> MavMessage {
        let n = self.mission.items[0].len();
        let state = if n == 0 {
            MissionState::MISSION_STATE_NO_MISSION
        } else if self.mission.done {
            MissionState::MISSION_STATE_COMPLETE
        } else if self.mode == Mode::Mission {
            MissionState::MISSION_STATE_ACTIVE
        } else {
            MissionState::MISSION_STATE_NOT_STARTED
        };
        MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
            seq: self.mission_seq.min(n.saturating_sub(1)) as u16,
            total: n as u16,
            mission_state: state,
            mission_mode: u8::from(self.mode == Mode::Mission),
            mission_id: 0,
            fence_id: 0,
            rally_points_id: 0,
        })
    }
}

/// A MISSION_ITEM (coordinates as floats: degrees, or metres in a local frame)
/// as the MISSION_ITEM_INT it stands for (1e-7 degrees, or 1e-4 m in LOCAL_NED),
/// which is how every list is stored.
fn item_int(it: &MISSION_ITEM_DATA) -> MISSION_ITEM_INT_DATA {
    let scale = if it.frame == MavFrame::MAV_FRAME_LOCAL_NED {
        1e4
    } else {
        1e7
    };
    // out of i32 (a latitude past the range, or NaN) stays out of range for the
    // checks after: NaN becomes 0, a large value saturates
    let fixed = |v: f32| (v as f64 * scale).round() as i32;
    MISSION_ITEM_INT_DATA {
        param1: it.param1,
        param2: it.param2,
        param3: it.param3,
        param4: it.param4,
        x: fixed(it.x),
        y: fixed(it.y),
        z: it.z,
        seq: it.seq,
        command: it.command,
        target_system: it.target_system,
        target_component: it.target_component,
        frame: it.frame,
        current: it.current,
        autocontinue: it.autocontinue,
        mission_type: it.mission_type,
    }
}

/// The navigation commands: those with a position to fly to.
fn is_nav(c: MavCmd) -> bool {
    use MavCmd::*;
    matches!(
        c,
        MAV_CMD_NAV_WAYPOINT
            | MAV_CMD_NAV_TAKEOFF
            | MAV_CMD_NAV_LAND
            | MAV_CMD_NAV_LOITER_UNLIM
            | MAV_CMD_NAV_LOITER_TIME
    )
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;

    /// MISSION_COUNT of `count` mission items, to the vehicle.
    fn mission_count(count: u16) -> MavMessage {
        MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count,
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            opaque_id: 0,
        })
    }

    fn item(seq: u16, command: MavCmd, x_dm: i32, y_dm: i32, z: f32) -> MavMessage {
        MavMessage::MISSION_ITEM_INT(item_data(seq, command, x_dm, y_dm, z))
    }

    fn item_data(seq: u16, command: MavCmd, x_dm: i32, y_dm: i32, z: f32) -> MISSION_ITEM_INT_DATA {
        MISSION_ITEM_INT_DATA {
            seq,
            command,
            x: x_dm,
            y: y_dm,
            z,
            target_system: 1,
            frame: MavFrame::MAV_FRAME_LOCAL_NED,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            autocontinue: 1,
            ..MISSION_ITEM_INT_DATA::DEFAULT
        }
    }

    fn acks(v: &Vehicle) -> Vec<MavMissionResult> {
        sent(v)
            .filter_map(|m| match m {
                MavMessage::MISSION_ACK(a) => Some(a.mavtype),
                _ => None,
            })
            .collect()
    }

    /// A waypoint in a frame the vehicle does not read was stored and then
    /// counted as reached at once; one below the ground was flown into. Both
    /// refuse the upload, with the reason, and keep the mission before.
    #[test]
    fn an_unreadable_frame_or_a_waypoint_below_the_ground_refuses_the_upload() {
        let mut v = vehicle();
        v.out.clear();
        v.handle(inbound(mission_count(1), 255));
        v.handle(inbound(
            item(0, MavCmd::MAV_CMD_NAV_WAYPOINT, 0, 0, -2.0),
            255,
        ));
        assert_eq!(acks(&v), [MavMissionResult::MAV_MISSION_ACCEPTED]);
        for (frame, z, result, why) in [
            (
                MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
                5.0,
                MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME,
                "Mission refused: item 1: frame 11 not supported",
            ),
            (
                MavFrame::MAV_FRAME_MISSION,
                5.0,
                MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME,
                "Mission refused: item 1: frame 2 not supported",
            ),
            (
                MavFrame::MAV_FRAME_LOCAL_NED,
                50.0,
                MavMissionResult::MAV_MISSION_DENIED,
                "Mission refused: item 1: -50.0 m below ground",
            ),
            (
                MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                -3.0,
                MavMissionResult::MAV_MISSION_DENIED,
                "Mission refused: item 1: -3.0 m below ground",
            ),
        ] {
            v.out.clear();
            v.handle(inbound(mission_count(2), 255));
            v.handle(inbound(
                item(0, MavCmd::MAV_CMD_NAV_TAKEOFF, 0, 0, -3.0),
                255,
            ));
            let wp = MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
                frame,
                ..item_data(1, MavCmd::MAV_CMD_NAV_WAYPOINT, 1000, 0, z)
            });
            v.handle(inbound(wp, 255));
            assert_eq!(acks(&v), [result], "{frame:?}");
            assert!(
                texts(&v).iter().any(|t| t.starts_with(why)),
                "{:?}",
                texts(&v)
            );
            assert_eq!(v.mission.items[0].len(), 1, "the mission before is kept");
        }
        // a jump past the end
        v.out.clear();
        v.handle(inbound(mission_count(2), 255));
        v.handle(inbound(
            item(0, MavCmd::MAV_CMD_NAV_TAKEOFF, 0, 0, -3.0),
            255,
        ));
        let jump = MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            param1: 50.0,
            param2: 1.0,
            ..item_data(1, MavCmd::MAV_CMD_DO_JUMP, 0, 0, 0.0)
        });
        v.handle(inbound(jump, 255));
        assert_eq!(acks(&v), [MavMissionResult::MAV_MISSION_INVALID_PARAM1]);
        assert_eq!(texts(&v), ["Mission refused: item 1: DO_JUMP to 50 of 2"]);
        // a landing's altitude is not flown to: 0 m AMSL lands, below home or not
        v.out.clear();
        v.handle(inbound(mission_count(1), 255));
        let land = MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            frame: MavFrame::MAV_FRAME_GLOBAL_INT,
            ..item_data(0, MavCmd::MAV_CMD_NAV_LAND, 0, 0, 0.0)
        });
        v.handle(inbound(land, 255));
        assert_eq!(acks(&v), [MavMissionResult::MAV_MISSION_ACCEPTED]);
    }

    /// Older tools answer MISSION_REQUEST_INT with the float MISSION_ITEM: its
    /// items were ignored and the upload was cancelled after the retries.
    #[test]
    fn a_mission_of_float_items_is_taken_as_its_int_form() {
        let mut v = vehicle();
        v.out.clear();
        v.handle(inbound(mission_count(2), 255));
        let float = |seq, command, frame, x: f32, y: f32, z: f32| {
            MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
                seq,
                command,
                frame,
                x,
                y,
                z,
                target_system: 1,
                mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
                autocontinue: 1,
                ..MISSION_ITEM_DATA::DEFAULT
            })
        };
        v.handle(inbound(
            float(
                0,
                MavCmd::MAV_CMD_NAV_TAKEOFF,
                MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
                0.0,
                0.0,
                3.0,
            ),
            255,
        ));
        v.handle(inbound(
            float(
                1,
                MavCmd::MAV_CMD_NAV_WAYPOINT,
                MavFrame::MAV_FRAME_LOCAL_NED,
                1.5,
                -2.0,
                -4.0,
            ),
            255,
        ));
        assert_eq!(acks(&v), [MavMissionResult::MAV_MISSION_ACCEPTED]);
        let wp = &v.mission.items[0][1];
        assert_eq!((wp.x, wp.y, wp.z), (15000, -20000, -4.0));
        // LOCAL_NED x north, y east, z down: ENU (east, north, up)
        assert_eq!(v.item_position(wp), Some([-2.0, 1.5, 4.0]));
    }

    #[test]
    fn upload_then_fly_the_mission_to_its_landing() {
        let mut v = vehicle();
        v.out.clear();
        v.handle(inbound(mission_count(2), 255));
        // a wrong sequence number is answered with a request for the right one
        v.handle(inbound(
            item(1, MavCmd::MAV_CMD_NAV_WAYPOINT, 0, 0, -2.0),
            255,
        ));
        let asked: Vec<u16> = sent(&v)
            .filter_map(|m| match m {
                MavMessage::MISSION_REQUEST_INT(r) => Some(r.seq),
                _ => None,
            })
            .collect();
        assert_eq!(asked, [0, 0]);
        // 1 m north, 2 m up (x, y in 1e-4 m), then land there
        v.handle(inbound(
            item(0, MavCmd::MAV_CMD_NAV_WAYPOINT, 10000, 0, -2.0),
            255,
        ));
        v.handle(inbound(
            item(1, MavCmd::MAV_CMD_NAV_LAND, 10000, 0, 0.0),
            255,
        ));
        assert_eq!(acks(&v), [MavMissionResult::MAV_MISSION_ACCEPTED]);
        assert_eq!(v.mission.items[0].len(), 2);

        cmd(&mut v, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM, 255);
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_MISSION_START, [0.0; 7], 255),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
        assert_eq!(v.mode, Mode::Mission);
        run(&mut v, 20.0);
        let p = v.ned_position();
        let err = (p[0] - 1.0).hypot(p[1]);
        println!("landed at {p:?}, {err:.3} m from the item");
        assert!(!v.flying && v.mission.done, "landed and done");
        assert!(err < 0.1, "landed {err} m from the land item");
        assert!(p[2].abs() < 0.02, "on the ground: {p:?}");
    }

    #[test]
    fn an_upload_without_answers_is_cancelled() {
        let mut v = vehicle();
        v.handle(inbound(mission_count(3), 255));
        let mut cancelled = false;
        for _ in 0..(3.0 / v.cl.control_dt) as usize {
            v.tick();
            cancelled |= acks(&v).contains(&MavMissionResult::MAV_MISSION_OPERATION_CANCELLED);
            v.out.clear();
        }
        assert!(cancelled && v.mission.upload.is_none());
        assert!(v.mission.items[0].is_empty());
    }

    /// MISSION_COUNT and the items, from 255; the acknowledgements.
    fn upload(v: &mut Vehicle, items: &[MavMessage]) -> Vec<MavMissionResult> {
        v.out.clear();
        v.handle(inbound(mission_count(items.len() as u16), 255));
        for it in items {
            v.handle(inbound(it.clone(), 255));
        }
        acks(v)
    }

    /// Three waypoints 2 m up: here, 40 m north, 40 m north and east; flown
    /// until the vehicle is on its way to the second, 6 s after the first.
    /// Waypoint `seq` at `n` m north and `e` m east, `z` (NED, up negative).
    fn waypoint(seq: u16, n: i32, e: i32, z: f32) -> MavMessage {
        item(seq, MavCmd::MAV_CMD_NAV_WAYPOINT, n * 10000, e * 10000, z)
    }

    fn flying_a_mission() -> Vehicle {
        let mut v = vehicle();
        let wp = |seq, n, e| waypoint(seq, n, e, -2.0);
        let ok = upload(&mut v, &[wp(0, 0, 0), wp(1, 40, 0), wp(2, 40, 40)]);
        assert_eq!(ok, [MavMissionResult::MAV_MISSION_ACCEPTED]);
        cmd(&mut v, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM, 255);
        cmd(&mut v, MavCmd::MAV_CMD_MISSION_START, [0.0; 7], 255);
        while v.mission_seq == 0 {
            v.tick();
            v.out.clear();
        }
        run(&mut v, 6.0);
        assert!(v.flying && v.mode == Mode::Mission && v.mission_seq == 1);
        v
    }

    #[test]
    fn a_mission_that_ends_in_a_return_says_it_returns() {
        let mut v = vehicle();
        let ok = upload(
            &mut v,
            &[
                item(0, MavCmd::MAV_CMD_NAV_TAKEOFF, 0, 0, -2.0),
                item(1, MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 0, 0.0),
            ],
        );
        assert_eq!(ok, [MavMissionResult::MAV_MISSION_ACCEPTED]);
        cmd(&mut v, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM, 255);
        cmd(&mut v, MavCmd::MAV_CMD_MISSION_START, [0.0; 7], 255);
        let mut said = Vec::new();
        for _ in 0..(15.0 / v.cl.control_dt) as usize {
            v.tick();
            said.extend(texts(&v));
            v.out.clear();
            if v.mode == Mode::Rtl {
                break;
            }
        }
        assert_eq!(v.mode, Mode::Rtl);
        // it said "Mission finished, holding" and then returned
        assert!(
            said.iter().any(|t| t == "Mission finished, returning"),
            "{said:?}"
        );
        assert!(!said.iter().any(|t| t.contains("holding")), "{said:?}");
    }

    #[test]
    fn a_mission_cleared_in_flight_leaves_the_vehicle_loitering_where_it_is() {
        for by_count_0 in [false, true] {
            let mut v = flying_a_mission();
            let at = v.ned_position();
            v.out.clear();
            if by_count_0 {
                assert_eq!(
                    upload(&mut v, &[]),
                    [MavMissionResult::MAV_MISSION_ACCEPTED]
                );
            } else {
                v.handle(inbound(
                    MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
                        target_system: 1,
                        target_component: 1,
                        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
                    }),
                    255,
                ));
                assert_eq!(acks(&v), [MavMissionResult::MAV_MISSION_ACCEPTED]);
            }
            assert!(texts(&v).contains(&"No valid mission available, loitering".to_string()));
            assert_eq!(v.mode, Mode::Hold);
            assert!(v.mission.items[0].is_empty());
            run(&mut v, 8.0);
            let p = v.ned_position();
            let moved = (p[0] - at[0]).hypot(p[1] - at[1]);
            println!("count 0: {by_count_0}; cleared at {at:?}, now {p:?}, {moved:.2} m");
            // it brakes from 3 m/s to a stop where it was, not back to the first waypoint
            assert!(moved < 3.0 && p[0] > 10.0, "moved {moved} m to {p:?}");
            assert!(v.flying && v.mode == Mode::Hold);
        }
    }

    #[test]
    fn a_mission_uploaded_in_flight_is_flown_from_its_first_item() {
        let mut v = flying_a_mission();
        // an upload that is cancelled keeps the mission being flown
        v.handle(inbound(mission_count(2), 255));
        run(&mut v, 3.0);
        assert!(v.mission.upload.is_none() && v.mission.items[0].len() == 3);
        assert_eq!(v.mission_seq, 1);
        // a new one is accepted and taken up at once, from its first item
        let wp = |seq, n, e| waypoint(seq, n, e, -3.0);
        let new = [wp(0, 0, 5), wp(1, 0, 10)];
        assert_eq!(
            upload(&mut v, &new),
            [MavMissionResult::MAV_MISSION_ACCEPTED]
        );
        let said = texts(&v);
        assert!(
            said.contains(&"Mission changed: flying it from item 0".to_string()),
            "{said:?}"
        );
        assert_eq!((v.mission_seq, v.mode), (0, Mode::Mission));
        let mut reached = Vec::new();
        for _ in 0..(40.0 / v.cl.control_dt) as usize {
            v.tick();
            for m in sent(&v) {
                if let MavMessage::MISSION_ITEM_REACHED(r) = m {
                    reached.push(r.seq);
                }
            }
            v.out.clear();
        }
        let p = v.ned_position();
        println!("reached {reached:?}, at {p:?}");
        assert_eq!(reached, [0, 1]);
        assert!(
            v.mission.done && p[0].abs() < 0.3 && (p[1] - 10.0).abs() < 0.3,
            "{p:?}"
        );
    }
}

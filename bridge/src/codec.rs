//! MAVLink framing on datagrams: parse (CRC, length, signature, payload) with
//! every drop counted, and encode (MAVLink 2, optionally signed) as system 1,
//! component 1.

use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

use mavlink::dialects::common::{MavMessage, COMMAND_INT_DATA, COMMAND_LONG_DATA};
use mavlink::{MAVLinkV2MessageRaw, MavlinkVersion, Message, MessageData, SigningData};
use serde::Serialize;

/// Our identity (PX4 SITL: system 1, autopilot component 1).
pub const SYSTEM_ID: u8 = 1;
pub const COMPONENT_ID: u8 = 1;

const STX_V1: u8 = 0xFE;
const STX_V2: u8 = 0xFD;
const IFLAG_SIGNED: u8 = 0x01;

/// Counters shared by the network and control threads (no global state: one
/// instance per bridge, passed in an `Arc`).
#[derive(Default)]
pub struct Counters {
    pub datagrams: AtomicU64,
    pub bytes: AtomicU64,
    pub frames_ok: AtomicU64,
    pub frames_v1: AtomicU64,
    pub signed_ok: AtomicU64,
    /// Datagrams that held no valid frame at all.
    pub datagrams_dropped: AtomicU64,
    pub junk_bytes: AtomicU64,
    pub drop_bad_crc: AtomicU64,
    pub drop_truncated: AtomicU64,
    pub drop_unknown_msg: AtomicU64,
    pub drop_bad_payload: AtomicU64,
    pub drop_bad_signature: AtomicU64,
    pub drop_incompat_flags: AtomicU64,
    pub drop_queue_full: AtomicU64,
    pub drop_not_for_us: AtomicU64,
    /// State-changing messages refused by the security policy.
    pub refused_unsigned: AtomicU64,
    pub refused_not_allowed: AtomicU64,
    /// Set-points rejected for NaN/out-of-range values or the geofence.
    pub rejected_values: AtomicU64,
    pub rejected_fence: AtomicU64,
    pub commands: AtomicU64,
    pub commands_unsupported: AtomicU64,
    pub tx_frames: AtomicU64,
    pub tx_errors: AtomicU64,
    /// Control steps that had not returned when the watchdog looked (a plant
    /// FMU whose doStep hangs): one per stall.
    pub control_stalls: AtomicU64,
}

macro_rules! snapshot_fields {
    ($($f:ident),*) => {
        #[derive(Clone, Debug, Default, Serialize)]
        pub struct CountersSnapshot { $(pub $f: u64,)* }
        impl Counters {
            pub fn snapshot(&self) -> CountersSnapshot {
                CountersSnapshot { $($f: self.$f.load(Relaxed),)* }
            }
        }
    };
}
snapshot_fields!(
    datagrams,
    bytes,
    frames_ok,
    frames_v1,
    signed_ok,
    datagrams_dropped,
    junk_bytes,
    drop_bad_crc,
    drop_truncated,
    drop_unknown_msg,
    drop_bad_payload,
    drop_bad_signature,
    drop_incompat_flags,
    drop_queue_full,
    drop_not_for_us,
    refused_unsigned,
    refused_not_allowed,
    rejected_values,
    rejected_fence,
    commands,
    commands_unsupported,
    tx_frames,
    tx_errors,
    control_stalls
);

#[inline]
pub fn inc(c: &AtomicU64) {
    c.fetch_add(1, Relaxed);
}

/// One decoded frame.
#[derive(Clone, Debug)]
pub struct Inbound {
    pub link: usize,
    pub version: MavlinkVersion,
    pub sysid: u8,
    pub compid: u8,
    pub msgid: u32,
    /// Carried a valid signature for the configured key.
    pub signed: bool,
    pub msg: Decoded,
}

#[derive(Clone, Debug)]
pub enum Decoded {
    Msg(Box<MavMessage>),
    /// A COMMAND_LONG / COMMAND_INT whose command id is not in the dialect:
    /// it still gets its ACK (UNSUPPORTED).
    UnknownCommand {
        command: u16,
        target_system: u8,
        target_component: u8,
    },
}

/// Why a candidate frame was dropped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Drop {
    Truncated,
    BadCrc,
    UnknownMsg,
    BadPayload,
    BadSignature,
    IncompatFlags,
}

/// Parses datagrams; verifies signatures when a key is configured.
pub struct Parser {
    pub signing: Option<SigningData>,
    /// Signed frames with a timestamp at or below this are replays (persisted).
    pub min_timestamp: u64,
    pub max_timestamp_seen: u64,
}

impl Parser {
    pub fn new(signing: Option<SigningData>, min_timestamp: u64) -> Self {
        Parser {
            signing,
            min_timestamp,
            max_timestamp_seen: min_timestamp,
        }
    }

    /// Parse every frame in `buf`; valid ones go to `out`, drops are counted.
    /// Returns the number of valid frames.
    pub fn parse_datagram(
        &mut self,
        link: usize,
        buf: &[u8],
        c: &Counters,
        out: &mut Vec<Inbound>,
    ) -> usize {
        inc(&c.datagrams);
        c.bytes.fetch_add(buf.len() as u64, Relaxed);
        let (_, ok) = self.scan(link, buf, c, out, false, None);
        if ok == 0 {
            inc(&c.datagrams_dropped);
        }
        ok
    }

    /// Parse the complete frames at the start of a byte stream (TCP). Returns
    /// the number of bytes consumed: an incomplete frame at the end stays in
    /// the caller's buffer for the next read. Drops are counted as for datagrams
    /// (the caller counts the bytes it reads).
    pub fn parse_stream(&mut self, buf: &[u8], c: &Counters, out: &mut Vec<Inbound>) -> usize {
        self.scan(0, buf, c, out, true, None).0
    }

    /// [`Parser::parse_stream`], also noting the message id (from its header) of
    /// every whole frame dropped for a bad CRC or payload.
    pub fn parse_stream_noting_drops(
        &mut self,
        buf: &[u8],
        c: &Counters,
        out: &mut Vec<Inbound>,
        dropped: &mut Vec<u32>,
    ) -> usize {
        self.scan(0, buf, c, out, true, Some(dropped)).0
    }

    /// The frames of `buf`: (bytes consumed, valid frames). In a `stream` an
    /// incomplete frame ends the scan (the rest has not arrived yet); in a
    /// datagram it is dropped as truncated.
    fn scan(
        &mut self,
        link: usize,
        buf: &[u8],
        c: &Counters,
        out: &mut Vec<Inbound>,
        stream: bool,
        mut dropped: Option<&mut Vec<u32>>,
    ) -> (usize, usize) {
        let mut i = 0;
        let mut ok = 0;
        while i < buf.len() {
            let b = buf[i];
            if b != STX_V1 && b != STX_V2 {
                inc(&c.junk_bytes);
                i += 1;
                continue;
            }
            match self.parse_frame(link, &buf[i..]) {
                Ok((len, inbound)) => {
                    inc(&c.frames_ok);
                    if inbound.version == MavlinkVersion::V1 {
                        inc(&c.frames_v1);
                    }
                    if inbound.signed {
                        inc(&c.signed_ok);
                    }
                    out.push(inbound);
                    ok += 1;
                    i += len;
                }
                Err((_, Drop::Truncated)) if stream => break,
                Err((len, why)) => {
                    if let (Some(d), Drop::BadCrc | Drop::BadPayload) =
                        (dropped.as_deref_mut(), why)
                    {
                        let h = &buf[i..];
                        d.push(if h[0] == STX_V2 {
                            u32::from_le_bytes([h[7], h[8], h[9], 0])
                        } else {
                            h[5] as u32
                        });
                    }
                    match why {
                        Drop::Truncated => inc(&c.drop_truncated),
                        Drop::BadCrc => inc(&c.drop_bad_crc),
                        Drop::UnknownMsg => inc(&c.drop_unknown_msg),
                        Drop::BadPayload => inc(&c.drop_bad_payload),
                        Drop::BadSignature => inc(&c.drop_bad_signature),
                        Drop::IncompatFlags => inc(&c.drop_incompat_flags),
                    }
                    // a frame with a good CRC is skipped whole, otherwise resync after the STX
                    i += len.max(1);
                }
            }
        }
        (i, ok)
    }

    /// Parse one frame at the start of `b` (b[0] is an STX). Ok: (frame length, frame).
    fn parse_frame(&mut self, link: usize, b: &[u8]) -> Result<(usize, Inbound), (usize, Drop)> {
        let v2 = b[0] == STX_V2;
        let hdr = if v2 { 10 } else { 6 };
        if b.len() < hdr + 2 {
            return Err((b.len(), Drop::Truncated));
        }
        let plen = b[1] as usize;
        let (incompat, seq_sys_comp, msgid) = if v2 {
            (
                b[2],
                (b[5], b[6]),
                u32::from_le_bytes([b[7], b[8], b[9], 0]),
            )
        } else {
            (0, (b[3], b[4]), b[5] as u32)
        };
        let _ = seq_sys_comp;
        let signed = v2 && incompat & IFLAG_SIGNED != 0;
        let total = hdr + plen + 2 + if signed { 13 } else { 0 };
        if b.len() < total {
            return Err((1, Drop::Truncated));
        }
        if v2 && incompat & !IFLAG_SIGNED != 0 {
            // unknown incompatibility flags (incl. 32-bit system ids): must drop
            return Err((1, Drop::IncompatFlags));
        }
        let known = MavMessage::default_message_from_id(msgid).is_some();
        if !known {
            return Err((1, Drop::UnknownMsg));
        }
        let extra = MavMessage::extra_crc(msgid);
        let crc = mavlink::calculate_crc(&b[1..hdr + plen], extra);
        let got = u16::from_le_bytes([b[hdr + plen], b[hdr + plen + 1]]);
        if crc != got {
            return Err((1, Drop::BadCrc));
        }
        let (sysid, compid) = (seq_sys_comp.0, seq_sys_comp.1);
        let sig_ok = match (signed, &self.signing) {
            (true, Some(sd)) => {
                let mut raw = [0u8; 283];
                raw[..total].copy_from_slice(&b[..total]);
                let raw = MAVLinkV2MessageRaw::from_bytes_unparsed(raw);
                let ts = raw.signature_timestamp();
                if ts <= self.min_timestamp || !sd.verify_signature(&raw) {
                    return Err((total, Drop::BadSignature));
                }
                self.max_timestamp_seen = self.max_timestamp_seen.max(ts);
                true
            }
            // unsigned, or signed but we have no key: cannot verify, treat as unsigned
            _ => false,
        };
        self.decode(
            link,
            v2,
            sysid,
            compid,
            msgid,
            &b[hdr..hdr + plen],
            sig_ok,
            total,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn decode(
        &self,
        link: usize,
        v2: bool,
        sysid: u8,
        compid: u8,
        msgid: u32,
        payload: &[u8],
        signed: bool,
        total: usize,
    ) -> Result<(usize, Inbound), (usize, Drop)> {
        let version = if v2 {
            MavlinkVersion::V2
        } else {
            MavlinkVersion::V1
        };
        let msg = match MavMessage::parse(version, msgid, payload) {
            Ok(m) => Decoded::Msg(Box::new(m)),
            Err(_) if msgid == COMMAND_LONG_DATA::ID || msgid == COMMAND_INT_DATA::ID => {
                // COMMAND_LONG: command u16 at 28, targets at 30/31; COMMAND_INT: 28/30/31 too
                let mut p = [0u8; 35];
                let n = payload.len().min(35);
                p[..n].copy_from_slice(&payload[..n]);
                Decoded::UnknownCommand {
                    command: u16::from_le_bytes([p[28], p[29]]),
                    target_system: p[30],
                    target_component: p[31],
                }
            }
            Err(_) => return Err((total, Drop::BadPayload)),
        };
        Ok((
            total,
            Inbound {
                link,
                version,
                sysid,
                compid,
                msgid,
                signed,
                msg,
            },
        ))
    }
}

/// Encode one message as MAVLink 2 from (1, 1), signed when `signing` is given.
pub fn encode(msg: &MavMessage, seq: u8, signing: Option<&SigningData>, out: &mut Vec<u8>) {
    encode_as(SYSTEM_ID, msg, seq, signing, out)
}

/// [`encode`] from system `sysid` (PX4 instance N is system N + 1), component 1.
pub fn encode_as(
    sysid: u8,
    msg: &MavMessage,
    seq: u8,
    signing: Option<&SigningData>,
    out: &mut Vec<u8>,
) {
    let header = mavlink::MavHeader {
        system_id: sysid as u32,
        component_id: COMPONENT_ID,
        sequence: seq,
    };
    let mut raw = MAVLinkV2MessageRaw::new();
    match signing {
        Some(sd) => {
            raw.serialize_message_for_signing(header, msg);
            sd.sign_message(&mut raw);
        }
        None => raw.serialize_message(header, msg),
    }
    out.extend_from_slice(raw.raw_bytes());
}

/// COMMAND_ACK for a command id outside the dialect (the typed message cannot
/// hold it), from system `sysid`, component 1.
pub fn encode_raw_ack(
    sysid: u8,
    command: u16,
    result: u8,
    target: (u8, u8),
    seq: u8,
    signing: Option<&SigningData>,
    out: &mut Vec<u8>,
) {
    use mavlink::dialects::common::{MavCmd, MavResult, COMMAND_ACK_DATA};
    let msg = MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
        command: MavCmd::MAV_CMD_NAV_WAYPOINT,
        result: MavResult::MAV_RESULT_ACCEPTED,
        progress: 0,
        result_param2: 0,
        target_system: target.0,
        target_component: target.1,
    });
    let header = mavlink::MavHeader {
        system_id: sysid as u32,
        component_id: COMPONENT_ID,
        sequence: seq,
    };
    let mut raw = MAVLinkV2MessageRaw::new();
    if signing.is_some() {
        raw.serialize_message_for_signing(header, &msg);
    } else {
        raw.serialize_message(header, &msg);
    }
    // patch command (payload offset 0..2) and result (2), then the CRC
    let mut bytes = raw.into_inner();
    let plen = bytes[1] as usize;
    // the payload may have been truncated to < 3 bytes when zero: rebuild it at full length
    let full = 10usize;
    let mut payload = [0u8; 10];
    payload[..plen].copy_from_slice(&bytes[10..10 + plen]);
    payload[0..2].copy_from_slice(&command.to_le_bytes());
    payload[2] = result;
    let mut plen2 = full;
    while plen2 > 1 && payload[plen2 - 1] == 0 {
        plen2 -= 1;
    }
    bytes[1] = plen2 as u8;
    bytes[10..10 + plen2].copy_from_slice(&payload[..plen2]);
    let crc = mavlink::calculate_crc(&bytes[1..10 + plen2], MavMessage::extra_crc(77));
    bytes[10 + plen2..12 + plen2].copy_from_slice(&crc.to_le_bytes());
    let mut raw = MAVLinkV2MessageRaw::from_bytes_unparsed(bytes);
    if let Some(sd) = signing {
        sd.sign_message(&mut raw);
    }
    out.extend_from_slice(raw.raw_bytes());
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::*;

    fn hb() -> MavMessage {
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 7,
            ..HEARTBEAT_DATA::DEFAULT
        })
    }

    #[test]
    fn round_trip_and_drops() {
        let c = Counters::default();
        let mut p = Parser::new(None, 0);
        let mut buf = Vec::new();
        encode(&hb(), 0, None, &mut buf);
        let mut out = Vec::new();
        assert_eq!(p.parse_datagram(0, &buf, &c, &mut out), 1);
        assert_eq!(out[0].sysid, 1);
        // flip a payload byte: CRC fails
        let mut bad = buf.clone();
        bad[11] ^= 0x55;
        out.clear();
        assert_eq!(p.parse_datagram(0, &bad, &c, &mut out), 0);
        assert_eq!(c.drop_bad_crc.load(Relaxed), 1);
        // truncated
        assert_eq!(p.parse_datagram(0, &buf[..buf.len() - 3], &c, &mut out), 0);
        assert!(c.drop_truncated.load(Relaxed) >= 1);
        assert_eq!(c.datagrams_dropped.load(Relaxed), 2);
    }

    #[test]
    fn signed_frames_verify() {
        let key = [7u8; 32];
        let tx = SigningData::from_config(mavlink::SigningConfig::new(key, 0, true, false));
        let rx = SigningData::from_config(mavlink::SigningConfig::new(key, 0, false, true));
        let c = Counters::default();
        let mut p = Parser::new(Some(rx), 0);
        let mut buf = Vec::new();
        encode(&hb(), 0, Some(&tx), &mut buf);
        let mut out = Vec::new();
        assert_eq!(p.parse_datagram(0, &buf, &c, &mut out), 1);
        assert!(out[0].signed);
        // replay of the same frame is refused
        assert_eq!(p.parse_datagram(0, &buf, &c, &mut out), 0);
        assert_eq!(c.drop_bad_signature.load(Relaxed), 1);
        // wrong key
        let other =
            SigningData::from_config(mavlink::SigningConfig::new([9u8; 32], 0, true, false));
        buf.clear();
        encode(&hb(), 1, Some(&other), &mut buf);
        assert_eq!(p.parse_datagram(0, &buf, &c, &mut out), 0);
    }

    #[test]
    fn unknown_command_still_decodes_its_id() {
        let c = Counters::default();
        let mut p = Parser::new(None, 0);
        let mut buf = Vec::new();
        encode_raw_ack(SYSTEM_ID, 31999, 3, (255, 0), 0, None, &mut buf);
        // our typed parser cannot hold command 31999, so check the frame by hand
        let plen = buf[1] as usize;
        assert_eq!(u16::from_le_bytes([buf[10], buf[11]]), 31999);
        assert_eq!(buf[12], 3);
        let crc = mavlink::calculate_crc(&buf[1..10 + plen], MavMessage::extra_crc(77));
        assert_eq!(crc.to_le_bytes(), [buf[10 + plen], buf[11 + plen]]);
        let mut out = Vec::new();
        // build a COMMAND_LONG and patch its command id
        let msg = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            target_system: 1,
            target_component: 1,
            ..COMMAND_LONG_DATA::DEFAULT
        });
        let mut raw = MAVLinkV2MessageRaw::new();
        raw.serialize_message(
            mavlink::MavHeader {
                system_id: 255,
                component_id: 0,
                sequence: 0,
            },
            &msg,
        );
        let mut b = raw.into_inner();
        let plen = b[1] as usize;
        let mut payload = [0u8; 33];
        payload[..plen].copy_from_slice(&b[10..10 + plen]);
        payload[28..30].copy_from_slice(&31999u16.to_le_bytes());
        b[1] = 33;
        b[10..43].copy_from_slice(&payload);
        let crc = mavlink::calculate_crc(&b[1..43], MavMessage::extra_crc(76));
        b[43..45].copy_from_slice(&crc.to_le_bytes());
        out.clear();
        assert_eq!(p.parse_datagram(0, &b[..45], &c, &mut out), 1);
        match &out[0].msg {
            Decoded::UnknownCommand { command, .. } => assert_eq!(*command, 31999),
            m => panic!("{m:?}"),
        }
    }

    #[test]
    fn a_stream_keeps_an_incomplete_frame_and_resyncs_after_a_bad_one() {
        let c = Counters::default();
        let mut p = Parser::new(None, 0);
        let mut a = Vec::new();
        encode_as(3, &hb(), 0, None, &mut a);
        let mut bad = a.clone();
        *bad.last_mut().unwrap() ^= 0xFF;
        // a bad frame, a good one, and half of a third
        let mut buf = [bad, a.clone(), a[..5].to_vec()].concat();
        let mut out = Vec::new();
        let used = p.parse_stream(&buf, &c, &mut out);
        assert_eq!((out.len(), out[0].sysid), (1, 3));
        assert_eq!(used, buf.len() - 5);
        assert_eq!(c.snapshot().drop_bad_crc, 1);
        let mut ids = Vec::new();
        let mut q = Parser::new(None, 0);
        let mut bad = a.clone();
        bad[12] ^= 0x55;
        q.parse_stream_noting_drops(&bad, &c, &mut out, &mut ids);
        assert_eq!(ids, [0]); // HEARTBEAT
                              // the rest arrives
        buf.drain(..used);
        buf.extend_from_slice(&a[5..]);
        out.clear();
        assert_eq!(p.parse_stream(&buf, &c, &mut out), a.len());
        assert_eq!(out.len(), 1);
    }
}

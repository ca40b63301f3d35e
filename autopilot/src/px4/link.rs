//! The TCP link to PX4 of `px4-sim`: MAVLink frames out and in, the peer's
//! messages queued in order, and the optional .tlog of both directions.

use std::io::{Read, Write};
use std::net::TcpStream;

use mavlink::dialects::common::*;
use mavlink::MessageData;
use rotorsim_bridge::codec::{self, Counters, Decoded, Parser};

/// What arrived from the peer, in order.
pub(super) enum Taken {
    /// A decoded message and its sender (system, component).
    Msg(u8, u8, Box<MavMessage>),
    /// A whole HIL_ACTUATOR_CONTROLS frame dropped for a bad CRC or payload.
    MalformedActuator,
}

pub(super) struct Link {
    pub(super) stream: TcpStream,
    pub(super) parser: Parser,
    pub(super) counters: Counters,
    pub(super) buf: Vec<u8>,
    pub(super) pending: std::collections::VecDeque<Taken>,
    pub(super) seq: u8,
    pub(super) tlog: Option<std::io::BufWriter<std::fs::File>>,
    /// The peer's reply stamps are not its lockstep clock: a reply stamped
    /// before the latest sensor message is the answer to it.
    pub(super) ignore_stamps: bool,
}

impl Link {
    pub(super) fn send(&mut self, msgs: &[MavMessage], t_us: u64) -> std::io::Result<()> {
        let mut bytes = Vec::new();
        for m in msgs {
            let start = bytes.len();
            codec::encode(m, self.seq, None, &mut bytes);
            self.seq = self.seq.wrapping_add(1);
            // the summary's frames.tx_frames
            codec::inc(&self.counters.tx_frames);
            if let Some(w) = &mut self.tlog {
                w.write_all(&t_us.to_be_bytes())?;
                w.write_all(&bytes[start..])?;
            }
        }
        self.stream.write_all(&bytes)
    }

    /// Record a message taken from the peer (re-encoded with its sender's ids,
    /// sequence 0) when a .tlog is written.
    pub(super) fn record_in(
        &mut self,
        sysid: u8,
        compid: u8,
        m: &MavMessage,
        t_us: u64,
    ) -> std::io::Result<()> {
        if let Some(w) = &mut self.tlog {
            let mut raw = mavlink::MAVLinkV2MessageRaw::new();
            let header = mavlink::MavHeader {
                system_id: sysid as u32,
                component_id: compid,
                sequence: 0,
            };
            raw.serialize_message(header, m);
            w.write_all(&t_us.to_be_bytes())?;
            w.write_all(raw.raw_bytes())?;
        }
        Ok(())
    }

    /// Read what has arrived (blocking up to the socket's timeout) into `pending`.
    /// Ok(false): the peer closed.
    pub(super) fn fill(&mut self) -> std::io::Result<bool> {
        let mut chunk = [0u8; 4096];
        let n = self.stream.read(&mut chunk)?;
        if n == 0 {
            return Ok(false);
        }
        self.buf.extend_from_slice(&chunk[..n]);
        self.counters
            .bytes
            .fetch_add(n as u64, std::sync::atomic::Ordering::Relaxed);
        self.parse_pending();
        Ok(true)
    }

    /// Parse the frames `buf` holds into `pending`; an incomplete one stays.
    pub(super) fn parse_pending(&mut self) {
        let mut out = Vec::new();
        let mut dropped = Vec::new();
        let used = self.parser.parse_stream_noting_drops(
            &self.buf,
            &self.counters,
            &mut out,
            &mut dropped,
        );
        self.buf.drain(..used);
        // (the order of a dropped frame among good ones does not matter: one
        // step per reply either way)
        for _ in dropped
            .iter()
            .filter(|&&id| id == HIL_ACTUATOR_CONTROLS_DATA::ID)
        {
            self.pending.push_back(Taken::MalformedActuator);
        }
        for i in out {
            if let Decoded::Msg(m) = i.msg {
                self.pending.push_back(Taken::Msg(i.sysid, i.compid, m));
            }
        }
    }

    /// An incomplete frame that has waited `lost_after` for its end while the
    /// peer waits for the next sensor message: a false start (a stray 0xFE or
    /// 0xFD, a header claiming more than comes) or a frame cut off with nothing
    /// after it. Its first byte is dropped (counted as a truncated frame) and the
    /// rest parsed again, which finds a reply behind a false start. A cut-off
    /// HIL_ACTUATOR_CONTROLS (its header names it) with no reply behind it is
    /// the unreadable reply, taken as a malformed one: the step goes on. False
    /// when nothing was pending.
    pub(super) fn resync(&mut self) -> bool {
        if self.buf.is_empty() {
            return false;
        }
        let msgid = match self.buf[0] {
            0xFD if self.buf.len() >= 10 => {
                Some(self.buf[7] as u32 | (self.buf[8] as u32) << 8 | (self.buf[9] as u32) << 16)
            }
            0xFE if self.buf.len() >= 6 => Some(self.buf[5] as u32),
            _ => None,
        };
        codec::inc(&self.counters.drop_truncated);
        self.buf.remove(0);
        self.parse_pending();
        let replied = self.pending.iter().any(|t| match t {
            Taken::MalformedActuator => true,
            Taken::Msg(_, _, m) => matches!(**m, MavMessage::HIL_ACTUATOR_CONTROLS(_)),
        });
        if msgid == Some(HIL_ACTUATOR_CONTROLS_DATA::ID) && !replied {
            self.pending.push_back(Taken::MalformedActuator);
        }
        true
    }
}

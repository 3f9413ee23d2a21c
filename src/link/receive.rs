//! The reception task: reads raw frames, enforces and *observes* MAVLink 2
//! signing, decodes, and hands each message on — mission-protocol messages to
//! the transfer queue, heartbeats to [`Heartbeats`], everything else to the
//! telemetry subscriber.
//!
//! Frames are read raw (`recv_raw`) and decoded here rather than by the
//! `mavlink` crate's `recv`, so that signing is enforced and observed: the
//! crate, when given a `SigningConfig` with `allow_unsigned = false`, does drop
//! unsigned and badly signed frames, but silently — and we want to log the drops
//! and to tell the user "wrong key?" or "the vehicle signs its messages" when a
//! transfer fails.

// The deprecated MISSION_ITEM / MISSION_REQUEST are forwarded on purpose (legacy vehicles).
#![allow(deprecated)]

use std::sync::Arc;

use mavlink::dialects::ardupilotmega::{MavMessage, MavMissionResult, MISSION_ACK_DATA};
use mavlink::error::{MessageReadError, ParserError};
use mavlink::{
    AsyncMavConnection, MAVLinkMessageRaw, MavHeader, MavlinkVersion, Message, MessageData,
    SigningData,
};
use tokio::sync::{mpsc, watch};

use crate::link::codec::{raw_item, RawItem};
use crate::link::stats::{bump, Counters};
use crate::link::telemetry::{Heartbeats, Subscriber};

/// The socket, as the `mavlink` crate opens it.
pub(crate) type Conn = mavlink::AsyncConnection<MavMessage>;

/// What the reception task needs.
pub(crate) struct Reception {
    /// The socket.
    pub(crate) conn: Arc<Conn>,
    /// With a key: the crate's signing state and the key itself.
    pub(crate) signing: Option<(Arc<SigningData>, [u8; 32])>,
    /// Counters shared with the link.
    pub(crate) counters: Arc<Counters>,
    /// Mission-protocol messages, to the transfer under way.
    pub(crate) mission: mpsc::Sender<(MavHeader, Inbound)>,
    /// Heartbeat tracking shared with the link.
    pub(crate) heartbeats: Arc<Heartbeats>,
    /// The telemetry subscriber shared with the link.
    pub(crate) telemetry: Arc<Subscriber>,
    /// Set when the socket ends (TCP peer closed).
    pub(crate) closed: watch::Sender<bool>,
}

/// What the reception task hands to a transfer.
#[derive(Debug, Clone)]
pub(crate) enum Inbound {
    /// A decoded mission-protocol message (boxed: it is far larger than a raw item).
    Message(Box<MavMessage>),
    /// A mission item the dialect cannot decode (unknown command, frame or
    /// mission type), as raw numbers.
    RawItem(RawItem),
}

/// Offset of `MISSION_ACK`'s `type` byte in its payload (after the target
/// system and component).
pub(crate) const MISSION_ACK_TYPE_OFFSET: usize = 2;

/// Runs until the socket ends.
pub(crate) async fn receive_loop(ctx: Reception) {
    loop {
        let raw = match ctx.conn.recv_raw().await {
            Ok(raw) => raw,
            Err(MessageReadError::Io(e)) => {
                tracing::debug!("link receive ended: {e}");
                break;
            }
            Err(e) => {
                tracing::debug!("receive error: {e}");
                continue;
            }
        };
        bump(&ctx.counters.frames);
        let signed = matches!(&raw, MAVLinkMessageRaw::V2(v2) if v2.incompatibility_flags() & mavlink::consts::v2::IFLAG_SIGNED != 0);
        if !passes_signing(&ctx, &raw, signed) {
            continue;
        }
        let header = MavHeader {
            system_id: raw.system_id(),
            component_id: raw.component_id(),
            sequence: raw.sequence(),
        };
        let msg = match decode(&raw) {
            Ok(m) => m,
            Err(e) => {
                bump(&ctx.counters.undecodable);
                match raw_item(raw.message_id(), raw.payload()) {
                    Some(item) => {
                        tracing::debug!(
                            "mission item {} with command {} / frame {} / mission type {} \
                             outside the dialect ({e}): passed on as raw numbers",
                            item.item.seq,
                            item.item.command,
                            item.item.frame,
                            item.item.mission_type
                        );
                        to_transfer(&ctx, header, Inbound::RawItem(item));
                    }
                    None => {
                        tracing::debug!("undecodable frame (msg id {}): {e}", raw.message_id())
                    }
                }
                continue;
            }
        };
        dispatch(&ctx, header, msg, signed);
    }
    let _ = ctx.closed.send(true);
}

/// Whether the frame may be used: with a key, only frames signed with it (and
/// not replayed); every drop is counted and logged. Without a key every frame
/// passes and signed ones are counted.
fn passes_signing(ctx: &Reception, raw: &MAVLinkMessageRaw, signed: bool) -> bool {
    let Some((sd, key)) = &ctx.signing else {
        if signed {
            bump(&ctx.counters.signed_without_key);
        }
        return true;
    };
    let v2 = match raw {
        MAVLinkMessageRaw::V2(v2) if sd.verify_signature(v2) => return true,
        MAVLinkMessageRaw::V2(v2) if signed => v2,
        _ => {
            bump(&ctx.counters.dropped_unsigned);
            tracing::debug!(
                "dropped an unsigned frame (msg id {}) from {}/{}: signing is required",
                raw.message_id(),
                raw.system_id(),
                raw.component_id()
            );
            return false;
        }
    };
    let mut sig = [0u8; mavlink::consts::v2::SIGNATURE_VALUE_SIZE];
    v2.calculate_signature(key, &mut sig);
    if sig == v2.signature_value() {
        bump(&ctx.counters.dropped_replay);
        tracing::debug!(
            "dropped a frame (msg id {}) from {}/{}: replayed signature timestamp",
            raw.message_id(),
            raw.system_id(),
            raw.component_id()
        );
    } else {
        bump(&ctx.counters.dropped_bad_signature);
        tracing::debug!(
            "dropped a frame (msg id {}) from {}/{}: signature does not match our key",
            raw.message_id(),
            raw.system_id(),
            raw.component_id()
        );
    }
    false
}

/// Hands a decoded message on: heartbeats are tracked, mission messages go to
/// the transfer queue, the rest to the telemetry subscriber; a full queue
/// drops the message and counts it.
fn dispatch(ctx: &Reception, header: MavHeader, msg: MavMessage, signed: bool) {
    if let MavMessage::HEARTBEAT(hb) = &msg {
        ctx.heartbeats
            .on_heartbeat(&header, hb, signed, &ctx.counters);
    }
    if is_mission_message(&msg) {
        to_transfer(ctx, header, Inbound::Message(Box::new(msg)));
    } else if !ctx.telemetry.forward(header, msg) {
        bump(&ctx.counters.queue_overflow);
    }
}

/// Queues a mission-protocol message for the transfer (a full queue drops it
/// and counts it).
fn to_transfer(ctx: &Reception, header: MavHeader, inbound: Inbound) {
    bump(&ctx.counters.mission_messages);
    if ctx.mission.try_send((header, inbound)).is_err() {
        bump(&ctx.counters.queue_overflow);
    }
}

/// The messages of the mission protocol (what a transfer consumes).
fn is_mission_message(msg: &MavMessage) -> bool {
    matches!(
        msg,
        MavMessage::MISSION_ITEM(_)
            | MavMessage::MISSION_REQUEST(_)
            | MavMessage::MISSION_COUNT(_)
            | MavMessage::MISSION_CLEAR_ALL(_)
            | MavMessage::MISSION_ACK(_)
            | MavMessage::MISSION_REQUEST_INT(_)
            | MavMessage::MISSION_ITEM_INT(_)
            | MavMessage::MISSION_REQUEST_LIST(_)
    )
}

/// Whether the dialect defines `MAV_MISSION_RESULT` `code`: a `MISSION_ACK`
/// payload that is all zeros (valid) but for its result decodes exactly then.
fn is_known_result(code: u8) -> bool {
    let mut p = [0u8; MISSION_ACK_TYPE_OFFSET + 1];
    p[MISSION_ACK_TYPE_OFFSET] = code;
    MISSION_ACK_DATA::deser(MavlinkVersion::V2, &p).is_ok()
}

/// Decodes a raw frame; a `MISSION_ACK` whose result is not a value the spec
/// defines is decoded as `MAV_MISSION_ERROR` (a refusal must not be ignored).
pub(crate) fn decode(raw: &MAVLinkMessageRaw) -> Result<MavMessage, ParserError> {
    let payload = raw.payload();
    if raw.message_id() == MISSION_ACK_DATA::ID {
        if let Some(&code) = payload.get(MISSION_ACK_TYPE_OFFSET) {
            if !is_known_result(code) {
                tracing::warn!(
                    "MISSION_ACK with unknown result {code}, taken as MAV_MISSION_ERROR"
                );
                let mut p = payload.to_vec();
                p[MISSION_ACK_TYPE_OFFSET] = MavMissionResult::MAV_MISSION_ERROR as u8;
                return MavMessage::parse(raw.version(), raw.message_id(), &p);
            }
        }
    }
    MavMessage::parse(raw.version(), raw.message_id(), payload)
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use mavlink::dialects::ardupilotmega::{
        MavCmd, MavFrame, MavMissionType, HEARTBEAT_DATA, MISSION_CLEAR_ALL_DATA,
        MISSION_COUNT_DATA, MISSION_ITEM_DATA, MISSION_ITEM_INT_DATA, MISSION_REQUEST_DATA,
        MISSION_REQUEST_INT_DATA, MISSION_REQUEST_LIST_DATA,
    };
    use mavlink::MAVLinkV2MessageRaw;
    use proptest::prelude::*;

    use super::*;
    use crate::link::transfer::{Transfer, TransferConfig, Upload};
    use crate::mission::MissionItem;

    #[test]
    fn result_codes_known_to_the_dialect() {
        // MAV_MISSION_RESULT defines 0..=15.
        assert!((0..=15).all(is_known_result));
        assert!(!is_known_result(16));
        assert!(!is_known_result(99));
    }

    #[test]
    fn unknown_ack_result_decoded_as_error() {
        let ack = MavMessage::MISSION_ACK(MISSION_ACK_DATA {
            target_system: 1,
            target_component: 1,
            mavtype: MavMissionResult::MAV_MISSION_NO_SPACE,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            opaque_id: 7,
        });
        let mut raw = MAVLinkV2MessageRaw::new();
        raw.serialize_message(MavHeader::default(), &ack);
        let mut bytes = raw.into_inner();
        // payload starts after STX + 9 header bytes
        bytes[10 + MISSION_ACK_TYPE_OFFSET] = 99;
        let patched = MAVLinkV2MessageRaw::from_bytes_unparsed(bytes);
        let m = decode(&MAVLinkMessageRaw::V2(patched)).unwrap();
        match m {
            MavMessage::MISSION_ACK(d) => {
                assert_eq!(d.mavtype, MavMissionResult::MAV_MISSION_ERROR)
            }
            other => panic!("{other:?}"),
        }
    }

    /// Message ids of the mission protocol (what the decoder hands to a transfer).
    const MISSION_IDS: [u32; 8] = [
        MISSION_ITEM_DATA::ID,
        MISSION_REQUEST_DATA::ID,
        MISSION_REQUEST_LIST_DATA::ID,
        MISSION_COUNT_DATA::ID,
        MISSION_CLEAR_ALL_DATA::ID,
        MISSION_ACK_DATA::ID,
        MISSION_REQUEST_INT_DATA::ID,
        MISSION_ITEM_INT_DATA::ID,
    ];

    fn wp(seq: u16) -> MissionItem {
        MissionItem {
            seq,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT as u8,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT as u16,
            current: u8::from(seq == 0),
            autocontinue: 1,
            param1: 0.0,
            param2: 1.0,
            param3: 0.0,
            param4: 0.0,
            x: 495_730_000 + i32::from(seq),
            y: 110_270_000,
            z: 40.0,
            mission_type: 0,
        }
    }

    /// A MAVLink 2 frame with an arbitrary payload (length and bytes) for one
    /// of the mission message ids, from system 1/1, as the reception task would
    /// see it once the CRC passed.
    fn frame(id_pick: usize, payload: &[u8], sys: u8) -> MAVLinkMessageRaw {
        let mut raw = MAVLinkV2MessageRaw::new();
        raw.serialize_message(
            MavHeader {
                system_id: u32::from(sys),
                component_id: 1,
                sequence: 0,
            },
            &MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()),
        );
        let mut bytes = raw.into_inner();
        let id = MISSION_IDS[id_pick % MISSION_IDS.len()];
        bytes[1] = payload.len() as u8;
        bytes[7..10].copy_from_slice(&id.to_le_bytes()[..3]);
        bytes[10..10 + payload.len()].copy_from_slice(payload);
        MAVLinkMessageRaw::V2(MAVLinkV2MessageRaw::from_bytes_unparsed(bytes))
    }

    #[test]
    fn crafted_frame_decodes() {
        // MISSION_REQUEST_INT (id 51, index 6) wire order: seq u16 LE, target
        // system, target component, mission_type: seq 3 for 255/190.
        let raw = frame(6, &[3, 0, 255, 190, 0], 1);
        match decode(&raw).unwrap() {
            MavMessage::MISSION_REQUEST_INT(d) => {
                assert_eq!((d.seq, d.target_system, d.target_component), (3, 255, 190))
            }
            other => panic!("{other:?}"),
        }
        // MISSION_ACK (id 47, index 5): target 255/190, type 0 = ACCEPTED.
        let raw = frame(5, &[255, 190, 0], 1);
        assert!(matches!(decode(&raw).unwrap(), MavMessage::MISSION_ACK(_)));
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

        /// Random byte strings through the decoder into an upload: never a
        /// panic, and success only after an ACCEPTED MISSION_ACK from the
        /// vehicle once every item was sent (requested, or probed ahead after
        /// a first request).
        #[test]
        fn random_frames_never_fake_an_upload(
            frames in prop::collection::vec(
                (0usize..8, prop::collection::vec(any::<u8>(), 0..60), prop::bool::weighted(0.9), 0u64..400),
                0..120,
            ),
            n in 1u16..5,
        ) {
            let items: Vec<MissionItem> = (0..n).map(wp).collect();
            let cfg = TransferConfig::default();
            let mut up = Upload::new(&items, 1, 1, cfg).unwrap();
            let mut now = Duration::ZERO;
            up.start(now);
            let mut requested = vec![false; usize::from(n)];
            // Items the upload sent (answers and, adaptive, probes ahead).
            let mut sent = vec![false; usize::from(n)];
            for (id, payload, from_vehicle, dt) in frames {
                now += Duration::from_millis(dt);
                let raw = frame(id, &payload, if from_vehicle { 1 } else { 7 });
                let Ok(msg) = decode(&raw) else { continue };
                let before = up.outcome().is_some();
                let h = MavHeader { system_id: raw.system_id(), component_id: raw.component_id(), sequence: 0 };
                let for_us = |t: u8| t == 255 || t == 0;
                match &msg {
                    MavMessage::MISSION_REQUEST_INT(d) if from_vehicle && for_us(d.target_system) && d.seq < n
                        && d.mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION => {
                        requested[usize::from(d.seq)] = true;
                    }
                    MavMessage::MISSION_REQUEST(d) if from_vehicle && for_us(d.target_system) && d.seq < n
                        && d.mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION => {
                        requested[usize::from(d.seq)] = true;
                    }
                    _ => {}
                }
                let mut out = up.on_message(&h, &msg, now);
                out.extend(up.on_tick(now));
                for m in &out {
                    if let MavMessage::MISSION_ITEM_INT(d) = m {
                        sent[usize::from(d.seq)] = true;
                    }
                }
                if !before {
                    if let Some(Ok(())) = up.outcome() {
                        let accepted = matches!(&msg, MavMessage::MISSION_ACK(a)
                            if a.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED);
                        prop_assert!(from_vehicle && accepted, "success without the vehicle's ACCEPTED ack: {:?}", msg);
                        prop_assert!(sent.iter().all(|&r| r), "success before every item was sent");
                        prop_assert!(requested.iter().any(|&r| r), "success without any request");
                    }
                }
            }
        }
    }
}

//! The part of the Foxglove WebSocket protocol (subprotocol `foxglove.websocket.v1`) the live view
//! speaks: the server sends `serverInfo`, `advertise` and `status` (JSON text) and Message Data
//! (binary, opcode 1); a client sends `subscribe` and `unsubscribe`. Everything else a client sends
//! is answered with an error status: the server declares no capability (no client publishing, no
//! parameters, no services, no `time` — Foxglove takes the time from the messages' log times).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// The WebSocket subprotocol a Foxglove client offers and the server selects.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";
/// The first byte of a Message Data frame.
pub const OP_MESSAGE_DATA: u8 = 1;
/// Bytes of a Message Data frame before the payload: opcode, u32 subscription id, u64 log time.
pub const MESSAGE_DATA_HEADER: usize = 1 + 4 + 8;

/// One channel as advertised: a port of the graph, JSON messages `{"values":[…]}` described by a
/// JSON Schema (the same as a recording's, so a layout works on both).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct AdvertisedChannel {
    pub id: u32,
    pub topic: String,
    pub encoding: &'static str,
    pub schema_name: &'static str,
    pub schema: &'static str,
    pub schema_encoding: &'static str,
}

/// A message the server sends as text.
#[derive(Debug, Serialize)]
#[serde(tag = "op", rename_all = "camelCase")]
pub enum ServerMessage<'a> {
    #[serde(rename_all = "camelCase")]
    ServerInfo {
        name: &'a str,
        capabilities: [&'static str; 0],
        metadata: &'a BTreeMap<String, String>,
        session_id: &'a str,
    },
    Advertise {
        channels: &'a [AdvertisedChannel],
    },
    Status {
        level: StatusLevel,
        message: String,
    },
}

impl ServerMessage<'_> {
    pub fn to_json(&self) -> String {
        // Serialising these types (strings, numbers, maps of strings) cannot fail.
        serde_json::to_string(self).unwrap_or_else(|_| "{}".into())
    }
}

/// How serious a status message is (the protocol's 0 info and 1 warning are not used).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StatusLevel {
    Error,
}

impl Serialize for StatusLevel {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u8(match self {
            StatusLevel::Error => 2,
        })
    }
}

/// One subscription a client asks for: its own id for it, and the channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct Subscription {
    pub id: u32,
    pub channel_id: u32,
}

/// A text message from a client that the server acts on.
#[derive(Debug, PartialEq, Eq)]
pub enum ClientMessage {
    Subscribe(Vec<Subscription>),
    Unsubscribe(Vec<u32>),
    /// A valid message of an operation this server does not offer (named).
    Unsupported(String),
}

#[derive(Deserialize)]
#[serde(tag = "op", rename_all = "camelCase")]
enum KnownOp {
    Subscribe {
        subscriptions: Vec<Subscription>,
    },
    #[serde(rename_all = "camelCase")]
    Unsubscribe {
        subscription_ids: Vec<u32>,
    },
}

#[derive(Deserialize)]
struct AnyOp {
    op: String,
}

/// Reads a client's text message, or says why it is not one. `max_entries` bounds the
/// subscriptions (or ids) one message may carry.
pub fn parse_client_message(text: &str, max_entries: usize) -> Result<ClientMessage, String> {
    let op: AnyOp = serde_json::from_str(text)
        .map_err(|e| format!("not a JSON object with an `op` field: {e}"))?;
    if op.op != "subscribe" && op.op != "unsubscribe" {
        return Ok(ClientMessage::Unsupported(op.op));
    }
    let known: KnownOp =
        serde_json::from_str(text).map_err(|e| format!("a malformed `{}`: {e}", op.op))?;
    let message = match known {
        KnownOp::Subscribe { subscriptions } => ClientMessage::Subscribe(subscriptions),
        KnownOp::Unsubscribe { subscription_ids } => ClientMessage::Unsubscribe(subscription_ids),
    };
    let entries = match &message {
        ClientMessage::Subscribe(s) => s.len(),
        ClientMessage::Unsubscribe(ids) => ids.len(),
        ClientMessage::Unsupported(_) => 0,
    };
    if entries > max_entries {
        return Err(format!(
            "`{}` with {entries} entries; at most {max_entries} in one message",
            op.op
        ));
    }
    Ok(message)
}

/// Writes a Message Data frame into `out` (cleared first): opcode 1, the subscription id (u32 LE),
/// the log time in ns (u64 LE), then the payload.
pub fn message_data(out: &mut Vec<u8>, subscription: u32, log_time_ns: u64, payload: &[u8]) {
    out.clear();
    out.reserve(MESSAGE_DATA_HEADER + payload.len());
    out.push(OP_MESSAGE_DATA);
    out.extend_from_slice(&subscription.to_le_bytes());
    out.extend_from_slice(&log_time_ns.to_le_bytes());
    out.extend_from_slice(payload);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_message_data_frame_is_opcode_subscription_time_payload_little_endian() {
        let mut out = vec![9; 3];
        message_data(&mut out, 0x0102_0304, 5_000_000_001, br#"{"values":[1.5]}"#);
        assert_eq!(out[0], 1);
        assert_eq!(out[1..5], [4, 3, 2, 1]);
        assert_eq!(
            u64::from_le_bytes(out[5..13].try_into().unwrap()),
            5_000_000_001
        );
        assert_eq!(&out[13..], br#"{"values":[1.5]}"#);
    }

    #[test]
    fn subscribe_and_unsubscribe_read_as_the_spec_writes_them() {
        let s =
            r#"{"op":"subscribe","subscriptions":[{"id":0,"channelId":3},{"id":1,"channelId":5}]}"#;
        assert_eq!(
            parse_client_message(s, 10),
            Ok(ClientMessage::Subscribe(vec![
                Subscription {
                    id: 0,
                    channel_id: 3
                },
                Subscription {
                    id: 1,
                    channel_id: 5
                },
            ]))
        );
        let u = r#"{"op":"unsubscribe","subscriptionIds":[0,1]}"#;
        assert_eq!(
            parse_client_message(u, 10),
            Ok(ClientMessage::Unsubscribe(vec![0, 1]))
        );
        assert_eq!(
            parse_client_message(r#"{"op":"getParameters","parameterNames":[]}"#, 10),
            Ok(ClientMessage::Unsupported("getParameters".into()))
        );
    }

    #[test]
    fn malformed_or_oversized_client_messages_are_refused_with_a_reason() {
        assert!(parse_client_message("[1,2]", 10).is_err());
        assert!(parse_client_message(
            r#"{"op":"subscribe","subscriptions":[{"id":-1,"channelId":0}]}"#,
            10
        )
        .is_err());
        let e = parse_client_message(r#"{"op":"unsubscribe","subscriptionIds":[1,2,3]}"#, 2)
            .unwrap_err();
        assert_eq!(e, "`unsubscribe` with 3 entries; at most 2 in one message");
    }

    #[test]
    fn server_messages_carry_the_fields_foxglove_reads() {
        let meta = BTreeMap::from([("graph".to_string(), "demo".to_string())]);
        let info = ServerMessage::ServerInfo {
            name: "myoflow",
            capabilities: [],
            metadata: &meta,
            session_id: "7",
        };
        assert_eq!(
            info.to_json(),
            r#"{"op":"serverInfo","name":"myoflow","capabilities":[],"metadata":{"graph":"demo"},"sessionId":"7"}"#
        );
        let channels = [AdvertisedChannel {
            id: 0,
            topic: "/subject/emg".into(),
            encoding: "json",
            schema_name: "myoflow.f64",
            schema: "{}",
            schema_encoding: "jsonschema",
        }];
        assert_eq!(
            ServerMessage::Advertise {
                channels: &channels
            }
            .to_json(),
            r#"{"op":"advertise","channels":[{"id":0,"topic":"/subject/emg","encoding":"json","schemaName":"myoflow.f64","schema":"{}","schemaEncoding":"jsonschema"}]}"#
        );
        let status = ServerMessage::Status {
            level: StatusLevel::Error,
            message: "no".into(),
        };
        assert_eq!(
            status.to_json(),
            r#"{"op":"status","level":2,"message":"no"}"#
        );
    }
}

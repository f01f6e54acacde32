//! The live view, seen as Foxglove sees it: a real WebSocket client (tungstenite) connects to
//! `myoflow run GRAPH --view ADDR` and to `myoflow view GRAPH` (a split graph over zenoh), reads
//! `serverInfo` and `advertise`, subscribes and decodes the Message Data frames — each sample's
//! values exactly the ramp at its log time, stamps increasing on the component's tick grid, as wide
//! as the port. Everything on 127.0.0.1, every wait bounded; nothing depends on how fast the
//! machine is (a slow viewer may lose samples, so only order and values are asserted).

mod zenoh_support;

use std::net::TcpStream;
use std::path::Path;
use std::time::{Duration, Instant};

use myoflow_components::shared::recording::format::SCHEMA_F64;
use serde_json::Value;
use tungstenite::client::IntoClientRequest;
use tungstenite::{ClientRequestBuilder, Message, WebSocket};
use zenoh_support::*;

const SUBPROTOCOL: &str = "foxglove.websocket.v1";

/// A 100 Hz three-channel ramp (`[t, 2t, 3t]`, t the graph time in s) and a 50 Hz sine.
fn write_graph(dir: &Path) -> std::path::PathBuf {
    let path = dir.join("live.toml");
    std::fs::write(
        &path,
        r#"[graph]
name = "live"
duration = "8 s"

[components.ramp]
kind = "source.signal"
rate = "100 Hz"
params = { waveform = "ramp", channels = 3, slope = [1.0, 2.0, 3.0] }

[components.hum]
kind = "source.signal"
rate = "50 Hz"
params = { waveform = "sine", amplitude = 0.5, frequency_hz = 2.0 }
"#,
    )
    .expect("write the graph");
    path
}

/// Connects as Foxglove does, offering the subprotocol (or not).
fn connect(port: u16, offer: bool) -> Result<WebSocket<TcpStream>, tungstenite::Error> {
    let stream = TcpStream::connect(("127.0.0.1", port)).expect("connect to the live view");
    stream
        .set_read_timeout(Some(Duration::from_secs(15)))
        .expect("set a read timeout");
    let uri = format!("ws://127.0.0.1:{port}/");
    let handshake = if offer {
        let request =
            ClientRequestBuilder::new(uri.parse().expect("a URI")).with_sub_protocol(SUBPROTOCOL);
        tungstenite::client::client(request, stream)
    } else {
        tungstenite::client::client(uri.into_client_request()?, stream)
    };
    let (ws, response) = handshake.map_err(|e| match e {
        tungstenite::HandshakeError::Failure(e) => e,
        tungstenite::HandshakeError::Interrupted(_) => {
            panic!("a blocking handshake was interrupted")
        }
    })?;
    let chosen = response
        .headers()
        .get("sec-websocket-protocol")
        .and_then(|v| v.to_str().ok());
    assert_eq!(chosen, Some(SUBPROTOCOL));
    Ok(ws)
}

/// The next text message, as JSON.
fn next_json(ws: &mut WebSocket<TcpStream>) -> Value {
    loop {
        match ws.read().expect("a message from the live view") {
            Message::Text(t) => return serde_json::from_str(t.as_str()).expect("JSON"),
            Message::Ping(_) | Message::Pong(_) => {}
            other => panic!("expected a text message, got {other:?}"),
        }
    }
}

/// The channel ids of the advertised topics, checking each channel's encoding and schema.
fn advertised(advertise: &Value) -> Vec<(String, u64)> {
    assert_eq!(advertise["op"], "advertise");
    advertise["channels"]
        .as_array()
        .expect("channels")
        .iter()
        .map(|c| {
            assert_eq!(c["encoding"], "json");
            assert_eq!(c["schemaEncoding"], "jsonschema");
            assert_eq!(c["schemaName"], "myoflow.f64");
            assert_eq!(c["schema"], SCHEMA_F64);
            (
                c["topic"].as_str().expect("topic").to_string(),
                c["id"].as_u64().expect("id"),
            )
        })
        .collect()
}

fn id_of(channels: &[(String, u64)], topic: &str) -> u64 {
    channels
        .iter()
        .find(|(t, _)| t == topic)
        .unwrap_or_else(|| panic!("{topic} not advertised in {channels:?}"))
        .1
}

/// One decoded Message Data frame: subscription id, log time in ns, values.
type Frame = (u32, u64, Vec<f64>);

fn decode(frame: &[u8]) -> Frame {
    assert!(frame.len() > 13, "a frame of {} bytes", frame.len());
    assert_eq!(frame[0], 1, "opcode of Message Data");
    let sub = u32::from_le_bytes(frame[1..5].try_into().expect("4 bytes"));
    let t = u64::from_le_bytes(frame[5..13].try_into().expect("8 bytes"));
    let payload: Value = serde_json::from_slice(&frame[13..]).expect("a JSON payload");
    let values = payload["values"]
        .as_array()
        .expect("values")
        .iter()
        .map(|v| v.as_f64().expect("a number"))
        .collect();
    (sub, t, values)
}

/// Reads until `n` frames of each subscription in `subs` arrived (or `timeout` passed); text
/// messages (status) in between are returned too.
fn collect_frames(
    ws: &mut WebSocket<TcpStream>,
    subs: &[u32],
    n: usize,
    timeout: Duration,
) -> (Vec<Frame>, Vec<Value>) {
    let until = Instant::now() + timeout;
    let (mut frames, mut texts) = (Vec::new(), Vec::new());
    let enough = |frames: &Vec<Frame>| {
        subs.iter()
            .all(|s| frames.iter().filter(|f| f.0 == *s).count() >= n)
    };
    while !enough(&frames) && Instant::now() < until {
        match ws.read() {
            Ok(Message::Binary(b)) => frames.push(decode(&b)),
            Ok(Message::Text(t)) => texts.push(serde_json::from_str(t.as_str()).expect("JSON")),
            Ok(Message::Close(_)) => break,
            Ok(_) => {}
            Err(e) => panic!("reading the live view: {e}"),
        }
    }
    (frames, texts)
}

/// Stamps strictly increase on the grid of `period_ns`.
fn assert_on_grid(stamps: &[u64], period_ns: u64) {
    assert!(!stamps.is_empty());
    for w in stamps.windows(2) {
        assert!(w[1] > w[0], "stamps {} then {}", w[0], w[1]);
    }
    for t in stamps {
        assert_eq!(t % period_ns, 0, "stamp {t} off the {period_ns} ns grid");
    }
}

#[test]
fn run_view_serves_the_running_graph_to_a_foxglove_client() {
    let dir = test_dir("live-view-run");
    let graph = write_graph(&dir);
    let port = free_port();
    let addr = format!("127.0.0.1:{port}");
    let mut run = Proc::spawn(&[
        "run",
        &graph.to_string_lossy(),
        "--clock",
        "wall",
        "--max-overruns",
        "100",
        "--max-lateness",
        "1 h",
        "--view",
        &addr,
    ]);
    assert!(
        run.wait_stderr("live view: ws://", Duration::from_secs(30))
            .is_some(),
        "{}",
        run.stderr_text()
    );

    // Not a Foxglove client: refused at the handshake.
    match connect(port, false) {
        Err(tungstenite::Error::Http(r)) => assert_eq!(r.status(), 400),
        Err(e) => panic!("expected HTTP 400, got {e}"),
        Ok(_) => panic!("a client without the subprotocol was accepted"),
    }

    let mut ws = connect(port, true).expect("the Foxglove handshake");
    let info = next_json(&mut ws);
    assert_eq!(info["op"], "serverInfo");
    assert_eq!(info["metadata"]["graph"], "live");
    assert_eq!(info["metadata"]["clock"], "wall");
    assert_eq!(info["capabilities"], serde_json::json!([]));
    let channels = advertised(&next_json(&mut ws));
    let mut topics: Vec<&str> = channels.iter().map(|(t, _)| t.as_str()).collect();
    topics.sort_unstable();
    assert_eq!(topics, ["/hum/out", "/ramp/out"]);

    // Sixteen clients at once, no more; a client message over 64 KiB closes its connection.
    let mut others: Vec<_> = (1..16)
        .map(|_| connect(port, true).expect("a client within the limit"))
        .collect();
    match connect(port, true) {
        Err(tungstenite::Error::Http(r)) => assert_eq!(r.status(), 503),
        Err(e) => panic!("expected HTTP 503, got {e}"),
        Ok(_) => panic!("a seventeenth client was accepted"),
    }
    let mut big = others.pop().expect("a client");
    let _ = big.send(Message::text("x".repeat(100 * 1024)));
    loop {
        match big.read() {
            Ok(Message::Text(_) | Message::Ping(_) | Message::Pong(_)) => {} // its serverInfo, advertise
            Ok(Message::Close(_)) => break,
            Ok(m) => panic!("after an oversized message: {m:?}"),
            Err(tungstenite::Error::Io(e))
                if e.kind() == std::io::ErrorKind::WouldBlock
                    || e.kind() == std::io::ErrorKind::TimedOut =>
            {
                panic!("the connection stayed open after an oversized message")
            }
            Err(_) => break,
        }
    }
    drop(others);

    let (ramp, hum) = (id_of(&channels, "/ramp/out"), id_of(&channels, "/hum/out"));
    let subscribe = serde_json::json!({
        "op": "subscribe",
        "subscriptions": [{"id": 7, "channelId": ramp}, {"id": 8, "channelId": hum}, {"id": 9, "channelId": 99}],
    });
    ws.send(Message::text(subscribe.to_string()))
        .expect("send subscribe");
    let (frames, texts) = collect_frames(&mut ws, &[7, 8], 30, Duration::from_secs(30));

    // The subscription to a channel that does not exist is refused with an error status.
    assert!(
        texts.iter().any(|t| t["op"] == "status"
            && t["level"] == 2
            && t["message"]
                .as_str()
                .unwrap_or("")
                .contains("no channel 99")),
        "{texts:?}"
    );
    let ramp_frames: Vec<_> = frames.iter().filter(|f| f.0 == 7).collect();
    let hum_frames: Vec<_> = frames.iter().filter(|f| f.0 == 8).collect();
    assert!(
        ramp_frames.len() >= 30 && hum_frames.len() >= 30,
        "{} ramp, {} hum frames",
        ramp_frames.len(),
        hum_frames.len()
    );
    for (_, t, values) in &ramp_frames {
        let s = *t as f64 / 1e9;
        assert_eq!(values, &vec![s, 2.0 * s, 3.0 * s], "ramp at {t} ns");
    }
    for (_, t, values) in &hum_frames {
        assert_eq!(values.len(), 1);
        assert!(
            values[0].is_finite() && values[0].abs() <= 0.5,
            "hum {values:?} at {t} ns"
        );
    }
    assert_on_grid(
        &ramp_frames.iter().map(|f| f.1).collect::<Vec<_>>(),
        10_000_000,
    );
    assert_on_grid(
        &hum_frames.iter().map(|f| f.1).collect::<Vec<_>>(),
        20_000_000,
    );

    // Unsubscribed from the ramp, the client keeps the sine until the run ends and closes. An
    // answered request after the unsubscribe marks the point after which no ramp frame may come
    // (what was queued before an answer is sent before it).
    ws.send(Message::text(
        r#"{"op":"unsubscribe","subscriptionIds":[7]}"#,
    ))
    .expect("send unsubscribe");
    let marker = r#"{"op":"subscribe","subscriptions":[{"id":10,"channelId":98}]}"#;
    ws.send(Message::text(marker)).expect("send the marker");
    let (mut before, mut after, mut marked) = (Vec::new(), Vec::new(), false);
    loop {
        match ws.read() {
            Ok(Message::Binary(b)) if marked => after.push(decode(&b)),
            Ok(Message::Binary(b)) => before.push(decode(&b)),
            Ok(Message::Text(t)) => {
                let status: Value = serde_json::from_str(t.as_str()).expect("JSON");
                marked |= status["message"]
                    .as_str()
                    .unwrap_or("")
                    .contains("no channel 98");
            }
            Ok(Message::Close(_)) => break,
            Ok(_) => {}
            Err(tungstenite::Error::ConnectionClosed | tungstenite::Error::AlreadyClosed) => break,
            Err(e) => panic!("reading the live view: {e}"),
        }
    }
    assert!(marked, "the marker's status never came");
    assert!(
        after.iter().all(|f| f.0 == 8),
        "ramp frames after the unsubscribe"
    );
    let hum: Vec<u64> = hum_frames
        .iter()
        .map(|f| f.1)
        .chain(
            before
                .iter()
                .chain(&after)
                .filter(|f| f.0 == 8)
                .map(|f| f.1),
        )
        .collect();
    assert_on_grid(&hum, 20_000_000);

    run.finish_ok(Duration::from_secs(30));
    let out = run.stdout_text();
    assert!(out.contains("live view: 16 client(s)"), "{out}");
}

#[test]
fn view_serves_a_split_graphs_topics_received_over_zenoh() {
    let dir = test_dir("live-view-split");
    let graph = SplitGraph::write(&dir, "12 s");
    let (mut a, mut b) = graph.run_both_present();
    let port = free_port();
    let addr = format!("127.0.0.1:{port}");
    let (ea, eb) = (graph.endpoint_a(), graph.endpoint_b());
    let mut view = Proc::spawn(&[
        "view",
        &graph.path.to_string_lossy(),
        "-e",
        &ea,
        "-e",
        &eb,
        "--addr",
        &addr,
        "--duration",
        "20 s",
    ]);
    assert!(
        view.wait_stderr("live view: ws://", Duration::from_secs(30))
            .is_some(),
        "{}",
        view.stderr_text()
    );
    let mut ws = connect(port, true).expect("the Foxglove handshake");
    let info = next_json(&mut ws);
    assert_eq!(info["metadata"]["graph"], GRAPH_NAME);
    assert_eq!(info["metadata"]["source"], "zenoh");
    let channels = advertised(&next_json(&mut ws));
    let (src, gain) = (id_of(&channels, "/src/out"), id_of(&channels, "/gain/out"));
    let subscribe = serde_json::json!({
        "op": "subscribe",
        "subscriptions": [{"id": 1, "channelId": src}, {"id": 2, "channelId": gain}],
    });
    ws.send(Message::text(subscribe.to_string()))
        .expect("send subscribe");
    let (frames, texts) = collect_frames(&mut ws, &[1, 2], 20, Duration::from_secs(30));
    assert!(texts.is_empty(), "{texts:?}");
    for sub in [1u32, 2] {
        let mine: Vec<_> = frames.iter().filter(|f| f.0 == sub).collect();
        assert!(
            mine.len() >= 20,
            "{} frames of subscription {sub}",
            mine.len()
        );
        for (_, t, values) in &mine {
            assert_eq!(values.len(), 1);
            if sub == 1 {
                assert_eq!(values[0], ramp(*t), "the ramp at {t} ns");
            } else {
                // In wall-clock time `gain` reads the latest ramp sample that has arrived from the
                // other host: twice the ramp at a tick at or before its own.
                let k = (values[0] / 2.0 * RATE_HZ as f64).round() as u64;
                assert_eq!(values[0], 2.0 * ramp(k * PERIOD_NS), "the gain at {t} ns");
                assert!(
                    k * PERIOD_NS <= *t,
                    "the gain at {t} ns is ahead of its input"
                );
            }
        }
        assert_on_grid(&mine.iter().map(|f| f.1).collect::<Vec<_>>(), PERIOD_NS);
    }
    drop(ws);
    view.kill();
    a.kill();
    b.kill();
}

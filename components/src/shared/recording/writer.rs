//! Writing a recording: the ports' samples go in batches, through bounded channels, to one writer
//! thread that encodes them and writes the MCAP file.
//!
//! - **No allocation in a tick**: each port owns [`BATCHES_PER_PORT`] batches of [`BATCH_SAMPLES`]
//!   samples, made when the recording is set up; a full batch goes to the writer and comes back
//!   empty. Memory is bounded by ports × batches × batch size.
//! - **When the disk is slower than the graph**: in simulated time the port waits for a batch to
//!   come back (the run slows, nothing is lost); in wall-clock time it never waits: the samples of a
//!   batch it cannot hand over are dropped and counted ([`RecordingSummary::dropped`]).
//! - **Nothing lost on a stop, readable after a kill**: the file is written as `FILE.partial` and
//!   renamed to `FILE` when the recording finishes (a killed run's `.partial` is kept by the next one
//!   as `STEM.interrupted-N.mcap`); the writer closes its chunk at least every
//!   [`FLUSH_EVERY`] of wall time, so a run killed outright leaves a file readable up to its last
//!   complete chunk.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crossbeam_channel::{bounded, Receiver, Sender};
use mcap::records::{MessageHeader, Metadata};
use myoflow_engine::port::ElemType;
use myoflow_engine::transport::{Outbound, TransportError};
use myoflow_engine::Time;

use super::format::{
    encode_sample, ComponentInfo, PortInfo, COMPONENT_METADATA, GRAPH_METADATA, PROFILE,
    SCHEMA_BOOL, SCHEMA_F64,
};
use crate::shared::files;

/// Samples per batch.
pub const BATCH_SAMPLES: usize = 64;
/// Batches each port owns.
pub const BATCHES_PER_PORT: usize = 4;
/// The longest the writer keeps a chunk open, in wall time.
pub const FLUSH_EVERY: Duration = Duration::from_millis(500);
/// Chunks are closed at this size (before compression).
const CHUNK_BYTES: u64 = 1 << 20;

/// What went wrong writing a recording.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("cannot write the recording {}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot write the recording {}: {source}", path.display())]
    Mcap {
        path: PathBuf,
        source: mcap::McapError,
    },
    #[error("the recording's writer thread stopped unexpectedly")]
    WriterLost,
}

/// One batch of one port's samples: stamps, and `width` values per stamp.
struct Batch {
    port: usize,
    times: Vec<u64>,
    values: Vec<f64>,
}

/// How a port hands its samples over when the writer is behind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pace {
    /// Simulated time: wait for the writer (lossless).
    Wait,
    /// Wall-clock time: never wait; drop and count.
    Drop,
}

/// What a finished recording wrote.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RecordingSummary {
    pub path: PathBuf,
    pub samples: u64,
    pub dropped: u64,
    pub bytes: u64,
}

/// A recording being written: the writer thread and the ports' ends.
pub struct Recorder {
    thread: Option<JoinHandle<Result<RecordingSummary, RecordError>>>,
    full: Option<Sender<Batch>>,
    returns: Vec<Receiver<Batch>>,
    ports: Vec<PortInfo>,
    pace: Pace,
    dropped: Arc<AtomicU64>,
}

impl Recorder {
    /// Starts recording `ports` of `components` to `path` (as `path.partial` until it finishes).
    /// `graph` is the graph's metadata record (name, host, seed, clock …).
    pub fn start(
        path: &Path,
        graph: std::collections::BTreeMap<String, String>,
        components: &[ComponentInfo],
        ports: Vec<PortInfo>,
        pace: Pace,
    ) -> Result<Recorder, RecordError> {
        let io = |source| RecordError::Io {
            path: path.to_path_buf(),
            source,
        };
        if let Some(kept) = files::keep_interrupted(path).map_err(io)? {
            tracing::warn!(
                "an interrupted run's recording was left at `{}`; kept as `{}`",
                files::partial_of(path).display(),
                kept.display()
            );
        }
        let partial = files::partial_of(path);
        let file = File::create(&partial).map_err(io)?;
        let mut mcap = open_writer(path, BufWriter::new(file))?;
        let mut channels = Vec::with_capacity(ports.len());
        let mcap_err = |source| RecordError::Mcap {
            path: path.to_path_buf(),
            source,
        };
        write_metadata(&mut mcap, GRAPH_METADATA, graph).map_err(mcap_err)?;
        for c in components {
            write_metadata(&mut mcap, COMPONENT_METADATA, c.to_metadata()).map_err(mcap_err)?;
        }
        for p in &ports {
            let (name, schema) = match p.elem {
                ElemType::F64 => ("myoflow.f64", SCHEMA_F64),
                ElemType::Bool => ("myoflow.bool", SCHEMA_BOOL),
            };
            let schema = mcap
                .add_schema(name, "jsonschema", schema.as_bytes())
                .map_err(mcap_err)?;
            let id = mcap
                .add_channel(schema, &p.topic(), "json", &p.to_metadata())
                .map_err(mcap_err)?;
            channels.push((id, p.elem));
        }
        let (full_tx, full_rx) = bounded::<Batch>(ports.len() * BATCHES_PER_PORT + 1);
        let mut returns_tx = Vec::with_capacity(ports.len());
        let mut returns = Vec::with_capacity(ports.len());
        for (k, p) in ports.iter().enumerate() {
            let (tx, rx) = bounded(BATCHES_PER_PORT);
            for _ in 0..BATCHES_PER_PORT {
                let _ = tx.send(Batch::new(k, p.width));
            }
            returns_tx.push(tx);
            returns.push(rx);
        }
        let writer = WriterThread {
            mcap,
            channels,
            sequences: vec![0; ports.len()],
            returns: returns_tx,
            path: path.to_path_buf(),
            partial,
        };
        let thread = std::thread::Builder::new()
            .name("myoflow-recorder".into())
            .spawn(move || writer.run(full_rx))
            .map_err(io)?;
        Ok(Recorder {
            thread: Some(thread),
            full: Some(full_tx),
            returns,
            ports,
            pace,
            dropped: Arc::new(AtomicU64::new(0)),
        })
    }

    /// The ports being recorded, in the order [`Recorder::port_sink`] takes.
    pub fn ports(&self) -> &[PortInfo] {
        &self.ports
    }

    /// The sink for port `k` ([`Recorder::ports`]), to attach to that output.
    pub fn port_sink(&self, k: usize) -> Box<dyn Outbound> {
        let full = self.full.clone().expect("the recorder is running");
        let returns = self.returns[k].clone();
        let current = returns.try_recv().ok();
        Box::new(PortSink {
            current,
            full,
            returns,
            pace: self.pace,
            dropped: self.dropped.clone(),
        })
    }

    /// Waits for every batch to be written (call after the run, when every port has stopped),
    /// closes the file and renames it to its final name.
    pub fn finish(mut self) -> Result<RecordingSummary, RecordError> {
        drop(self.full.take());
        let thread = self.thread.take().ok_or(RecordError::WriterLost)?;
        let mut summary = thread.join().map_err(|_| RecordError::WriterLost)??;
        summary.dropped = self.dropped.load(Ordering::Relaxed);
        Ok(summary)
    }
}

fn open_writer(
    path: &Path,
    out: BufWriter<File>,
) -> Result<mcap::Writer<BufWriter<File>>, RecordError> {
    mcap::WriteOptions::new()
        .profile(PROFILE)
        .library(concat!("myoflow ", env!("CARGO_PKG_VERSION")))
        .compression(Some(mcap::Compression::Lz4))
        .chunk_size(Some(CHUNK_BYTES))
        .create(out)
        .map_err(|source| RecordError::Mcap {
            path: path.to_path_buf(),
            source,
        })
}

fn write_metadata(
    mcap: &mut mcap::Writer<BufWriter<File>>,
    name: &str,
    metadata: std::collections::BTreeMap<String, String>,
) -> mcap::McapResult<()> {
    mcap.write_metadata(&Metadata {
        name: name.into(),
        metadata,
    })
}

impl Batch {
    fn new(port: usize, width: usize) -> Batch {
        Batch {
            port,
            times: Vec::with_capacity(BATCH_SAMPLES),
            values: Vec::with_capacity(BATCH_SAMPLES * width),
        }
    }
}

/// One port's end of a recording.
struct PortSink {
    current: Option<Batch>,
    full: Sender<Batch>,
    returns: Receiver<Batch>,
    pace: Pace,
    dropped: Arc<AtomicU64>,
}

impl PortSink {
    /// Hands the current batch to the writer and takes an empty one.
    fn hand_over(&mut self) {
        let Some(batch) = self.current.take() else {
            return;
        };
        if batch.times.is_empty() {
            self.current = Some(batch);
            return;
        }
        let next = match self.pace {
            Pace::Wait => {
                if self.full.send(batch).is_err() {
                    return;
                }
                self.returns.recv().ok()
            }
            Pace::Drop => match self.returns.try_recv() {
                Ok(empty) => {
                    let _ = self.full.send(batch);
                    Some(empty)
                }
                Err(_) => {
                    let mut batch = batch;
                    self.dropped
                        .fetch_add(batch.times.len() as u64, Ordering::Relaxed);
                    batch.times.clear();
                    batch.values.clear();
                    Some(batch)
                }
            },
        };
        self.current = next;
    }
}

impl Outbound for PortSink {
    fn send(&mut self, t: Time, values: &[f64]) -> Result<(), TransportError> {
        let Some(batch) = self.current.as_mut() else {
            self.dropped.fetch_add(1, Ordering::Relaxed);
            return Ok(());
        };
        batch.times.push(t.as_nanos());
        batch.values.extend_from_slice(values);
        if batch.times.len() >= BATCH_SAMPLES {
            self.hand_over();
        }
        Ok(())
    }

    fn watermark(&mut self, t: Time) {
        if t == Time(u64::MAX) {
            self.hand_over();
        }
    }
}

/// The writer thread's state.
struct WriterThread {
    mcap: mcap::Writer<BufWriter<File>>,
    /// Per port: its MCAP channel and element type.
    channels: Vec<(u16, ElemType)>,
    sequences: Vec<u32>,
    returns: Vec<Sender<Batch>>,
    path: PathBuf,
    partial: PathBuf,
}

impl WriterThread {
    fn run(mut self, full: Receiver<Batch>) -> Result<RecordingSummary, RecordError> {
        let mut text = String::with_capacity(256);
        let mut samples = 0u64;
        let mut flushed = Instant::now();
        let err = |path: &Path| {
            let path = path.to_path_buf();
            move |source| RecordError::Mcap { path, source }
        };
        loop {
            let batch = match full.recv_timeout(FLUSH_EVERY) {
                Ok(b) => b,
                Err(crossbeam_channel::RecvTimeoutError::Timeout) => {
                    self.mcap.flush().map_err(err(&self.path))?;
                    flushed = Instant::now();
                    continue;
                }
                Err(crossbeam_channel::RecvTimeoutError::Disconnected) => break,
            };
            samples += self
                .write_batch(&batch, &mut text)
                .map_err(err(&self.path))?;
            let mut batch = batch;
            batch.times.clear();
            batch.values.clear();
            let _ = self.returns[batch.port].send(batch);
            if flushed.elapsed() >= FLUSH_EVERY {
                self.mcap.flush().map_err(err(&self.path))?;
                flushed = Instant::now();
            }
        }
        self.mcap.finish().map_err(err(&self.path))?;
        drop(self.mcap);
        let io = |source| RecordError::Io {
            path: self.path.clone(),
            source,
        };
        std::fs::rename(&self.partial, &self.path).map_err(io)?;
        let bytes = std::fs::metadata(&self.path).map_err(io)?.len();
        Ok(RecordingSummary {
            path: self.path.clone(),
            samples,
            dropped: 0,
            bytes,
        })
    }

    fn write_batch(&mut self, batch: &Batch, text: &mut String) -> mcap::McapResult<u64> {
        let (channel_id, elem) = self.channels[batch.port];
        let width = batch.values.len() / batch.times.len().max(1);
        for (k, &t) in batch.times.iter().enumerate() {
            encode_sample(text, elem, &batch.values[k * width..(k + 1) * width]);
            let seq = &mut self.sequences[batch.port];
            self.mcap.write_to_known_channel(
                &MessageHeader {
                    channel_id,
                    sequence: *seq,
                    log_time: t,
                    publish_time: t,
                },
                text.as_bytes(),
            )?;
            *seq = seq.wrapping_add(1);
        }
        Ok(batch.times.len() as u64)
    }
}

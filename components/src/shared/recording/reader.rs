//! Reading a recording back: its graph and component records, its ports, and their samples.
//!
//! A file cut short (a run killed outright) is read up to its last complete record: what comes
//! after is reported in [`Recording::truncated`], not an error. A file is read whole into memory, so
//! its size is bounded ([`MAX_RECORDING_BYTES`]).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use mcap::read::LinearReader;
use mcap::records::Record;

use super::format::{decode_sample, ComponentInfo, PortInfo, COMPONENT_METADATA, GRAPH_METADATA};

/// The largest recording read, in bytes.
pub const MAX_RECORDING_BYTES: u64 = 4 << 30;

/// Why a recording cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("cannot read the recording {}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{} is {bytes} bytes, more than the {MAX_RECORDING_BYTES} a recording may have; split the run", path.display())]
    TooLarge { path: PathBuf, bytes: u64 },
    #[error("{} is not an MCAP recording: {message}", path.display())]
    NotMcap { path: PathBuf, message: String },
    #[error("{}: channel `{topic}` is not a myoflow port ({message})", path.display())]
    BadChannel {
        path: PathBuf,
        topic: String,
        message: String,
    },
    #[error("{}: message {index} on `{topic}` (at {log_time} ns): {message}", path.display())]
    BadMessage {
        path: PathBuf,
        topic: String,
        index: usize,
        log_time: u64,
        message: String,
    },
}

/// One recorded port and its samples, in file order.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedPort {
    pub info: PortInfo,
    /// Stamps, ns.
    pub times: Vec<u64>,
    /// `info.width` values per stamp.
    pub values: Vec<f64>,
}

impl RecordedPort {
    pub fn len(&self) -> usize {
        self.times.len()
    }
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }
    /// The values of sample `k`.
    pub fn sample(&self, k: usize) -> &[f64] {
        let w = self.info.width;
        &self.values[k * w..(k + 1) * w]
    }
}

/// A recording, as read.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    pub graph: BTreeMap<String, String>,
    pub components: Vec<ComponentInfo>,
    pub ports: Vec<RecordedPort>,
    /// Why reading stopped before the end of the file, when it did (a file cut short).
    pub truncated: Option<String>,
}

/// The bytes of the file at `path`, if it is no larger than [`MAX_RECORDING_BYTES`].
fn read_bounded(path: &Path) -> Result<Vec<u8>, ReadError> {
    let io = |source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    };
    let bytes = std::fs::metadata(path).map_err(io)?.len();
    if bytes > MAX_RECORDING_BYTES {
        return Err(ReadError::TooLarge {
            path: path.to_path_buf(),
            bytes,
        });
    }
    std::fs::read(path).map_err(io)
}

impl Recording {
    /// Reads `path`; with `only_component`, the samples of that component's ports only (the
    /// others are listed without samples).
    pub fn read(path: &Path, only_component: Option<&str>) -> Result<Recording, ReadError> {
        Recording::parse(&read_bounded(path)?, path, only_component, true)
    }

    /// Reads `path` for its layout and every sample's stamp, without decoding values (what
    /// `myoflow inspect` needs): every port's `values` stays empty.
    pub fn read_stamps(path: &Path) -> Result<Recording, ReadError> {
        Recording::parse(&read_bounded(path)?, path, None, false)
    }

    /// The port `component.port`, if recorded.
    pub fn port(&self, component: &str, port: &str) -> Option<&RecordedPort> {
        self.ports
            .iter()
            .find(|p| p.info.component == component && p.info.port == port)
    }

    /// The record of component `id`, if recorded.
    pub fn component(&self, id: &str) -> Option<&ComponentInfo> {
        self.components.iter().find(|c| c.id == id)
    }

    fn parse(
        data: &[u8],
        path: &Path,
        only: Option<&str>,
        decode: bool,
    ) -> Result<Recording, ReadError> {
        let not_mcap = |message: String| ReadError::NotMcap {
            path: path.to_path_buf(),
            message,
        };
        let reader = LinearReader::new(data).map_err(|e| not_mcap(e.to_string()))?;
        let mut rec = Recording::default();
        // MCAP channel id → index in `rec.ports`.
        let mut by_channel: BTreeMap<u16, usize> = BTreeMap::new();
        let mut scratch = Vec::new();
        let mut pending = Vec::new();
        for record in reader {
            match record {
                Ok(Record::Chunk { header, data }) => {
                    match mcap::read::ChunkReader::new(header, &data) {
                        Ok(inner) => {
                            for r in inner {
                                match r {
                                    Ok(r) => pending.push(r.into_owned()),
                                    Err(e) => {
                                        rec.truncated = Some(e.to_string());
                                        break;
                                    }
                                }
                            }
                        }
                        Err(e) => rec.truncated = Some(e.to_string()),
                    }
                    for r in pending.drain(..) {
                        rec.take(r, path, (only, decode), &mut by_channel, &mut scratch)?;
                    }
                }
                Ok(r) => rec.take(
                    r.into_owned(),
                    path,
                    (only, decode),
                    &mut by_channel,
                    &mut scratch,
                )?,
                Err(e) => {
                    rec.truncated = Some(e.to_string());
                    break;
                }
            }
            if rec.truncated.is_some() {
                break;
            }
        }
        Ok(rec)
    }

    fn take(
        &mut self,
        record: Record<'static>,
        path: &Path,
        (only, decode): (Option<&str>, bool),
        by_channel: &mut BTreeMap<u16, usize>,
        scratch: &mut Vec<f64>,
    ) -> Result<(), ReadError> {
        match record {
            Record::Metadata(m) if m.name == GRAPH_METADATA => self.graph = m.metadata,
            Record::Metadata(m) if m.name == COMPONENT_METADATA => {
                let c = ComponentInfo::from_metadata(&m.metadata).map_err(|message| {
                    ReadError::NotMcap {
                        path: path.to_path_buf(),
                        message: format!("a component record: {message}"),
                    }
                })?;
                if !self.components.iter().any(|o| o.id == c.id) {
                    self.components.push(c);
                }
            }
            Record::Channel(c) if !by_channel.contains_key(&c.id) => {
                let info = PortInfo::from_metadata(&c.metadata).map_err(|message| {
                    ReadError::BadChannel {
                        path: path.to_path_buf(),
                        topic: c.topic.clone(),
                        message,
                    }
                })?;
                by_channel.insert(c.id, self.ports.len());
                self.ports.push(RecordedPort {
                    info,
                    times: Vec::new(),
                    values: Vec::new(),
                });
            }
            Record::Message { header, data } => {
                let Some(&k) = by_channel.get(&header.channel_id) else {
                    return Ok(());
                };
                let port = &mut self.ports[k];
                if only.is_some_and(|c| c != port.info.component) {
                    return Ok(());
                }
                if !decode {
                    port.times.push(header.log_time);
                    return Ok(());
                }
                decode_sample(&data, port.info.elem, port.info.width, scratch).map_err(
                    |message| ReadError::BadMessage {
                        path: path.to_path_buf(),
                        topic: port.info.topic(),
                        index: port.times.len(),
                        log_time: header.log_time,
                        message,
                    },
                )?;
                port.times.push(header.log_time);
                port.values.extend_from_slice(scratch);
            }
            _ => {}
        }
        Ok(())
    }
}

//! Recordings of a graph's ports in MCAP ([`format`] says what is in one): written by
//! `myoflow run --record` and `sink.record` ([`writer`]), read by `source.replay` and
//! `myoflow inspect` ([`reader`]).

pub mod format;
pub mod reader;
pub mod writer;

pub use format::{ComponentInfo, InputInfo, PortInfo};
pub use reader::{ReadError, RecordedPort, Recording, MAX_RECORDING_BYTES};
pub use writer::{Pace, RecordError, Recorder, RecordingSummary};

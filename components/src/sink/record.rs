//! `sink.record`: records a chosen subset of a graph's signals to MCAP, in the layout of
//! `myoflow run --record`.

use std::collections::BTreeMap;
use std::path::PathBuf;

use myoflow_engine::transport::Outbound;
use myoflow_engine::{
    BuildEnv, BuildError, ClockMode, Component, ComponentError, ComponentKind, DeclareContext,
    StartContext, StepContext, WindowInput,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::shared::recording::{ComponentInfo, Pace, PortInfo, Recorder};

/// Records every sample that reaches its inputs, at its producer's exact stamp, to an MCAP file
/// laid out as `myoflow run --record` lays it out ([`crate::shared::recording::format`]).
///
/// Ports: one window input per entry of `inputs` (f64, `width` channels), each fed by the output
/// to record. No outputs.
///
/// Choices:
/// - **Named after what feeds it**: an input fed by `subject.emg` is recorded as channel
///   `/subject/emg` with that output's kind, rate, channel names and unit, and the producing
///   component's metadata record, so `source.replay` can stand in for `subject` from this file as
///   from a `--record` file. A component built alone (the test harness) has no producers: its
///   inputs are recorded under its own id (`/<id>/<input>`).
/// - **Every sample**: window inputs receive every producer sample since the previous tick, so
///   the sink may tick slower than what it records (a 100 Hz recorder keeps all of a 2 kHz EMG).
///   The recording ends at the recorder's last tick: what a producer publishes after it (the last
///   9 ms of a 1 kHz signal under a 100 Hz recorder) is not in the file, so give the recorder the
///   rate of the fastest signal it records to end with its producers.
/// - **Bounded, lossless in simulated time**: samples go in fixed batches to one writer thread;
///   in simulated time a full queue makes the run wait for the disk, in wall-clock time the
///   samples that cannot be handed over are dropped and counted (printed at stop), never waited
///   for. The file is `path.partial` until `stop` finishes it (an interrupted run's is kept by
///   the next as `STEM.interrupted-N.mcap`); chunks close at least every 0.5 s of wall time.
/// - f64 outputs only (a bool output is refused by the link's type check); `--record` records
///   bool ports.
/// - Refused when the graph loads: no inputs, an input name that is not a port name or is given
///   twice, a `path` that is a directory or outside the graph's and the current directory.
///   Refused when built: two inputs fed by the same output.
pub struct Record {
    inputs: Vec<WindowInput>,
    path: PathBuf,
    graph: BTreeMap<String, String>,
    components: Vec<ComponentInfo>,
    ports: Vec<PortInfo>,
    recorder: Option<Recorder>,
    /// Per input, where its samples go while recording.
    sinks: Vec<Box<dyn Outbound>>,
}

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RecordParams {
    /// The MCAP file to write, relative to the graph file's directory; an earlier run's file is
    /// replaced when this run's recording stops.
    pub path: PathBuf,
    /// The recorded inputs, each `{ name = "emg", width = 4 }`, linked in `inputs` of the graph
    /// (`inputs = { emg = "subject.emg" }`).
    pub inputs: Vec<RecordedSignal>,
}

/// One recorded input: its port name and its number of channels.
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RecordedSignal {
    pub name: String,
    pub width: usize,
}

impl RecordParams {
    fn check(&self) -> Result<(), BuildError> {
        if self.inputs.is_empty() {
            return Err(BuildError::param(
                "inputs",
                "names no input; give one `{ name, width }` per signal to record",
            ));
        }
        for (i, input) in self.inputs.iter().enumerate() {
            if self.inputs[..i].iter().any(|o| o.name == input.name) {
                return Err(BuildError::param(
                    &format!("inputs[{i}].name"),
                    format!("input `{}` is given twice", input.name),
                ));
            }
        }
        Ok(())
    }
}

impl Record {
    /// The channel of each input, named after the output that feeds it (or after this component
    /// when nothing does), and the producing components' records.
    fn layout(
        p: &RecordParams,
        env: &BuildEnv,
    ) -> Result<(Vec<PortInfo>, Vec<ComponentInfo>), BuildError> {
        let mut ports: Vec<PortInfo> = Vec::with_capacity(p.inputs.len());
        let mut components: Vec<ComponentInfo> = Vec::new();
        for (i, input) in p.inputs.iter().enumerate() {
            let port = match env.sources.iter().find(|s| s.input == input.name) {
                Some(s) => {
                    if !components.iter().any(|c| c.id == s.component) {
                        components.push(ComponentInfo::of(&s.component, &s.kind, s.rate, &s.ports));
                    }
                    PortInfo::of(&s.component, &s.kind, s.rate, &s.output)
                }
                None => own_port(env, input),
            };
            if let Some(j) = ports.iter().position(|q| q.topic() == port.topic()) {
                return Err(BuildError::param(
                    &format!("inputs[{i}]"),
                    format!(
                        "inputs `{}` and `{}` both record `{}.{}`; record it once",
                        p.inputs[j].name, input.name, port.component, port.port
                    ),
                ));
            }
            ports.push(port);
        }
        Ok((ports, components))
    }
}

/// Input `input` of a recorder with no producer behind it, as a channel of the recorder's own.
fn own_port(env: &BuildEnv, input: &RecordedSignal) -> PortInfo {
    PortInfo {
        component: env.id.clone(),
        kind: Record::KIND.into(),
        port: input.name.clone(),
        elem: myoflow_engine::port::ElemType::F64,
        width: input.width,
        rate: env.rate.fraction(),
        channels: Vec::new(),
        unit: String::new(),
        doc: String::new(),
    }
}

impl ComponentKind for Record {
    type Params = RecordParams;
    type Ports = Vec<WindowInput>;
    const KIND: &'static str = "sink.record";
    const DOC: &'static str =
        "Records every sample of its inputs, at their stamps, to MCAP (as `run --record` does).";

    fn declare(
        p: &RecordParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<Vec<WindowInput>, BuildError> {
        p.check()?;
        let path = cx.resolve_output("path", &p.path)?;
        if path.is_dir() {
            return Err(BuildError::param(
                "path",
                format!("`{}` is a directory; name a file", path.display()),
            ));
        }
        let doc = "every sample of the recorded output";
        Ok(p.inputs
            .iter()
            .map(|i| cx.window_input(&i.name, i.width, doc))
            .collect())
    }

    fn build(
        p: &RecordParams,
        inputs: Vec<WindowInput>,
        env: &BuildEnv,
    ) -> Result<Record, BuildError> {
        let (ports, components) = Record::layout(p, env)?;
        let mut graph = BTreeMap::new();
        graph.insert("graph".to_string(), env.graph.clone());
        graph.insert("recorder".to_string(), env.id.clone());
        Ok(Record {
            inputs,
            path: env.resolve(&p.path),
            graph,
            components,
            ports,
            recorder: None,
            sinks: Vec::new(),
        })
    }
}

impl Component for Record {
    fn start(&mut self, ctx: &mut StartContext<'_>) -> Result<(), ComponentError> {
        let pace = match ctx.clock() {
            ClockMode::Sim => Pace::Wait,
            ClockMode::Wall => Pace::Drop,
        };
        if let Some(dir) = self.path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| {
                ComponentError::failed(format!("cannot create `{}`: {e}", dir.display()))
            })?;
        }
        let mut graph = self.graph.clone();
        graph.insert("clock".into(), format!("{:?}", ctx.clock()).to_lowercase());
        let recorder = Recorder::start(
            &self.path,
            graph,
            &self.components,
            self.ports.clone(),
            pace,
        )
        .map_err(ComponentError::failed)?;
        self.sinks = (0..self.ports.len())
            .map(|k| recorder.port_sink(k))
            .collect();
        self.recorder = Some(recorder);
        Ok(())
    }

    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        for (input, sink) in self.inputs.iter().zip(&mut self.sinks) {
            for (t, values) in ctx.window(*input).iter() {
                sink.send(t, values).map_err(ComponentError::failed)?;
            }
        }
        Ok(())
    }

    fn stop(&mut self) -> Result<(), ComponentError> {
        for sink in &mut self.sinks {
            sink.watermark(myoflow_engine::Time(u64::MAX));
        }
        // The writer finishes when every port's end is gone.
        self.sinks.clear();
        let Some(recorder) = self.recorder.take() else {
            return Ok(());
        };
        let summary = recorder.finish().map_err(ComponentError::failed)?;
        tracing::info!(
            "recorded {} samples ({} dropped) to `{}`",
            summary.samples,
            summary.dropped,
            summary.path.display()
        );
        if summary.dropped > 0 {
            tracing::warn!(
                "`{}`: {} samples could not be written in time and were dropped",
                summary.path.display(),
                summary.dropped
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shared::recording::Recording;
    use crate::shared::scratch::ScratchDir;
    use myoflow_engine::{Harness, InputLink, Rate, Span, Time};

    fn recorder(dir: &ScratchDir, rate: Rate) -> Harness {
        let mut env = BuildEnv::standalone("rec", rate, 0);
        env.base_dir = dir.path().to_path_buf();
        let params = RecordParams {
            path: "out/r.mcap".into(),
            inputs: vec![RecordedSignal {
                name: "x".into(),
                width: 2,
            }],
        };
        Harness::with_env::<Record>(params, env).unwrap()
    }

    #[test]
    fn every_sample_up_to_its_last_tick_is_recorded_at_its_stamp_though_it_ticks_slower() {
        let dir = ScratchDir::new("record-sink");
        let mut h = recorder(&dir, Rate::hz(10).unwrap());
        let fast = Rate::hz(1000).unwrap();
        let link = InputLink {
            producer_rate: fast,
            policy: None,
            max_age: None,
        };
        h.link("x", link).unwrap();
        let rows: Vec<[f64; 2]> = (0..1000).map(|k| [k as f64, 0.1 * k as f64]).collect();
        h.feed_rows("x", fast, &rows).unwrap();
        h.run_for(Span::from_millis(1000)).unwrap();
        h.finish().unwrap();

        let rec = Recording::read(&dir.path().join("out/r.mcap"), None).unwrap();
        let port = rec
            .port("rec", "x")
            .expect("named after the recorder when built alone");
        // Ticks at 0, 0.1 … 0.9 s: the samples stamped up to 0.9 s, all of them.
        assert_eq!(port.len(), 901);
        for (k, row) in rows.iter().enumerate().take(901) {
            assert_eq!(Time(port.times[k]), fast.tick_time(k as u64));
            assert_eq!(port.sample(k), &row[..]);
        }
        assert!(!dir.path().join("out/r.mcap.partial").exists());
    }
}

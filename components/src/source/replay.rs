//! `source.replay`: stands in for a recorded component, publishing its recorded samples.

use std::path::PathBuf;

use myoflow_engine::port::ElemType;
use myoflow_engine::{
    BoolOutput, BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext,
    Output, StepContext,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::shared::files::some_names;
use crate::shared::recording::{ComponentInfo, InputInfo, RecordedPort, Recording};

/// Plays back one component of a recording made with `myoflow run --record` (or `sink.record`):
/// it has exactly that component's ports — the same output names, types and widths, and the same
/// inputs, which it accepts and ignores — so swapping a component's `kind` and `params` for
/// `source.replay` is the only edit a graph needs; ground-truth ports are there when they were
/// recorded.
///
/// Each sample is published at the tick whose time is its recorded stamp, and nothing at the
/// ticks where the component published nothing (a 30 Hz output of a 1 kHz component publishes
/// every 33rd or 34th tick, as live). After a port's last sample it publishes nothing more
/// (consumers hold it and can see it age through `max_age`).
///
/// Checked when the graph loads: the recording reads, holds the component, and the component's
/// `rate` is the recorded one. Checked when it is built: every sample of the component's ports
/// reads, and each port's stamps lie on the rate's tick grid in increasing order.
pub struct Replay {
    ports: Vec<ReplayPort>,
    recorded: Vec<RecordedPort>,
    /// Per port: the next sample to publish.
    cursor: Vec<usize>,
}

/// One replayed output.
#[derive(Clone, Copy, Debug)]
pub enum ReplayPort {
    F64(Output),
    Bool(BoolOutput),
}

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ReplayParams {
    /// The recording (MCAP), relative to the graph file's directory.
    pub path: PathBuf,
    /// The recorded component to play (default: this component's own id).
    #[serde(default)]
    pub component: Option<String>,
}

impl Replay {
    fn publish_due(&mut self, ctx: &mut StepContext<'_>) {
        let now = ctx.now().as_nanos();
        for (k, port) in self.ports.iter().enumerate() {
            let rec = &self.recorded[k];
            let at = self.cursor[k];
            if at >= rec.len() || rec.times[at] != now {
                match port {
                    ReplayPort::F64(o) => ctx.skip(*o),
                    ReplayPort::Bool(o) => ctx.skip(*o),
                }
                continue;
            }
            match port {
                ReplayPort::F64(o) => ctx.write(*o, rec.sample(at)),
                ReplayPort::Bool(o) => {
                    for (ch, v) in rec.sample(at).iter().enumerate() {
                        ctx.write_bool(*o, ch, *v != 0.0);
                    }
                }
            }
            self.cursor[k] = at + 1;
        }
    }
}

impl Component for Replay {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        self.publish_due(ctx);
        Ok(())
    }
}

/// The recorded component `p` names in the recording at `path`, and its ports, as the graph loads.
fn recorded_layout(
    p: &ReplayParams,
    own_id: &str,
    path: &std::path::Path,
) -> Result<(ComponentInfo, Recording), BuildError> {
    let id = p.component.as_deref().unwrap_or(own_id);
    // No component is named "", so no sample is decoded: the layout only.
    let layout = Recording::read(path, Some("")).map_err(BuildError::source)?;
    let Some(info) = layout.component(id).cloned() else {
        return Err(BuildError::param(
            "component",
            format!(
                "`{id}` was not recorded in `{}`; it holds {}",
                path.display(),
                some_names(layout.components.iter().map(|c| c.id.as_str()), 20)
            ),
        ));
    };
    Ok((info, layout))
}

fn declare_input(cx: &mut DeclareContext<'_>, i: &InputInfo) {
    let doc = "accepted as the recorded component's, and ignored";
    match (i.elem, i.window, i.required) {
        (ElemType::F64, true, _) => {
            cx.window_input(&i.name, i.width, doc);
        }
        (ElemType::F64, false, true) => {
            cx.input(&i.name, i.width, doc);
        }
        (ElemType::F64, false, false) => {
            cx.optional_input(&i.name, i.width, doc);
        }
        (ElemType::Bool, _, true) => {
            cx.bool_input(&i.name, i.width, doc);
        }
        (ElemType::Bool, _, false) => {
            cx.optional_bool_input(&i.name, i.width, doc);
        }
    }
}

impl ComponentKind for Replay {
    type Params = ReplayParams;
    type Ports = Vec<ReplayPort>;
    const KIND: &'static str = "source.replay";
    const DOC: &'static str =
        "Plays back a recorded component's ports at their recorded stamps, with its ports.";

    fn declare(
        p: &ReplayParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<Vec<ReplayPort>, BuildError> {
        let path = cx.resolve(&p.path);
        let own_id = cx.id().to_string();
        let (info, layout) = recorded_layout(p, &own_id, &path)?;
        if info.rate != cx.rate().fraction() {
            let (n, d) = info.rate;
            let recorded = myoflow_engine::Rate::new(n, d)
                .map_or_else(|_| format!("{n}/{d} Hz"), |r| r.to_string());
            return Err(BuildError::Invalid(format!(
                "`{}` ran at {recorded} when it was recorded; set this component's `rate = \"{recorded}\"`",
                info.id
            )));
        }
        for i in &info.inputs {
            declare_input(cx, i);
        }
        let mut ports = Vec::new();
        for r in layout.ports.iter().filter(|r| r.info.component == info.id) {
            let i = &r.info;
            let channels: Vec<&str> = i.channels.iter().map(String::as_str).collect();
            let port = match i.elem {
                ElemType::F64 => {
                    let o = cx.output(&i.port, i.width, &i.doc);
                    cx.describe(o, &channels, &i.unit);
                    ReplayPort::F64(o)
                }
                ElemType::Bool => {
                    let o = cx.bool_output(&i.port, i.width, &i.doc);
                    cx.describe(o, &channels, &i.unit);
                    ReplayPort::Bool(o)
                }
            };
            ports.push(port);
        }
        Ok(ports)
    }

    fn build(p: &ReplayParams, ports: Vec<ReplayPort>, env: &BuildEnv) -> Result<Self, BuildError> {
        let path = env.resolve(&p.path);
        let id = p.component.clone().unwrap_or_else(|| env.id.clone());
        let recording = Recording::read(&path, Some(&id)).map_err(BuildError::source)?;
        let recorded: Vec<RecordedPort> = recording
            .ports
            .into_iter()
            .filter(|r| r.info.component == id)
            .collect();
        if recorded.len() != ports.len() {
            return Err(BuildError::Invalid(format!(
                "`{}` changed while the graph was loading",
                path.display()
            )));
        }
        for r in &recorded {
            check_stamps(r, env)?;
        }
        if let Some(why) = &recording.truncated {
            tracing::warn!(
                "`{}` ends early (a run killed while recording?): replaying up to its last complete chunk ({why})",
                path.display()
            );
        }
        Ok(Replay {
            cursor: vec![0; ports.len()],
            ports,
            recorded,
        })
    }
}

/// Every stamp of `r` is a tick of the component's rate, after the one before.
fn check_stamps(r: &RecordedPort, env: &BuildEnv) -> Result<(), BuildError> {
    let mut previous = None;
    for (k, &t) in r.times.iter().enumerate() {
        let tick = env.rate.ticks_before(myoflow_engine::Time(t));
        let on_grid = env.rate.tick_time(tick).as_nanos() == t;
        if !on_grid || previous.is_some_and(|p| t <= p) {
            return Err(BuildError::Invalid(format!(
                "sample {k} of `{}` is stamped {t} ns, {}",
                r.info.topic(),
                if on_grid {
                    "not after the sample before"
                } else {
                    "between two ticks of the component's rate"
                }
            )));
        }
        previous = Some(t);
    }
    Ok(())
}

//! What a myoflow recording holds and how it is laid out in MCAP.
//!
//! - Profile `myoflow`. Times are graph time in nanoseconds from the graph's start (`log_time` =
//!   `publish_time` = the sample's stamp), so a replay publishes every sample at the instant it was
//!   published live.
//! - A metadata record `myoflow.graph` (graph name, host, seed, clock, recording start as UNIX ns), and
//!   one `myoflow.component` record per recorded component (`id`, `kind`, `rate`, and its inputs as
//!   JSON, so a replay can stand in for it without rewiring), written before any message.
//! - One channel per output port, topic `/<component>/<port>`, message encoding `json`, schema
//!   `myoflow.f64` or `myoflow.bool` (JSON Schema), with the port's description in the channel's
//!   metadata (`component`, `kind`, `port`, `elem`, `width`, `rate`, `channels`, `unit`, `doc`).
//! - A message is `{"values":[...]}`: numbers for an f64 port (shortest decimal that reads back to
//!   the same bits), `true`/`false` for a bool port. Foxglove plots `/emg/out.values[0]`; Python reads
//!   it with `json.loads(message.data)["values"]`.

use std::collections::BTreeMap;

use myoflow_engine::port::{ElemType, InputMode, OutputSpec, PortList};
use myoflow_engine::Rate;
use serde::{Deserialize, Serialize};

/// The MCAP profile of a myoflow recording.
pub const PROFILE: &str = "myoflow";
/// The name of the graph's metadata record.
pub const GRAPH_METADATA: &str = "myoflow.graph";
/// The name of each component's metadata record.
pub const COMPONENT_METADATA: &str = "myoflow.component";

/// The JSON Schema of an f64 port's messages.
pub const SCHEMA_F64: &str = r#"{"type":"object","properties":{"values":{"type":"array","items":{"type":"number"}}},"required":["values"]}"#;
/// The JSON Schema of a bool port's messages.
pub const SCHEMA_BOOL: &str = r#"{"type":"object","properties":{"values":{"type":"array","items":{"type":"boolean"}}},"required":["values"]}"#;

/// One recorded output port.
#[derive(Clone, Debug, PartialEq)]
pub struct PortInfo {
    pub component: String,
    pub kind: String,
    pub port: String,
    pub elem: ElemType,
    pub width: usize,
    /// The component's rate as `num/den` Hz.
    pub rate: (u64, u64),
    pub channels: Vec<String>,
    pub unit: String,
    pub doc: String,
}

impl PortInfo {
    /// Output `output` of component `component` (of `kind`, ticking at `rate`).
    pub fn of(component: &str, kind: &str, rate: Rate, output: &OutputSpec) -> PortInfo {
        PortInfo {
            component: component.into(),
            kind: kind.into(),
            port: output.name.clone(),
            elem: output.ty.elem,
            width: output.ty.width,
            rate: rate.fraction(),
            channels: output.channels.clone(),
            unit: output.unit.clone(),
            doc: output.doc.clone(),
        }
    }

    pub fn topic(&self) -> String {
        format!("/{}/{}", self.component, self.port)
    }

    /// The channel metadata this port is recorded with.
    pub fn to_metadata(&self) -> BTreeMap<String, String> {
        let mut m = BTreeMap::new();
        m.insert("component".into(), self.component.clone());
        m.insert("kind".into(), self.kind.clone());
        m.insert("port".into(), self.port.clone());
        m.insert("elem".into(), self.elem.to_string());
        m.insert("width".into(), self.width.to_string());
        m.insert("rate".into(), format!("{}/{}", self.rate.0, self.rate.1));
        m.insert(
            "channels".into(),
            serde_json::to_string(&self.channels).unwrap_or_else(|_| "[]".into()),
        );
        m.insert("unit".into(), self.unit.clone());
        m.insert("doc".into(), self.doc.clone());
        m
    }

    /// The port a channel's metadata describes, or why it describes none.
    pub fn from_metadata(m: &BTreeMap<String, String>) -> Result<PortInfo, String> {
        let get = |k: &str| m.get(k).cloned().ok_or_else(|| format!("no `{k}`"));
        let elem = match get("elem")?.as_str() {
            "f64" => ElemType::F64,
            "bool" => ElemType::Bool,
            other => return Err(format!("element type `{other}` is not f64 or bool")),
        };
        let width: usize = get("width")?
            .parse()
            .map_err(|_| "a width that is not a number".to_string())?;
        if width == 0 || width > myoflow_engine::port::MAX_WIDTH {
            return Err(format!(
                "width {width} is outside 1 … {}",
                myoflow_engine::port::MAX_WIDTH
            ));
        }
        let channels: Vec<String> =
            serde_json::from_str(&get("channels")?).map_err(|e| format!("channels: {e}"))?;
        Ok(PortInfo {
            component: get("component")?,
            kind: get("kind")?,
            port: get("port")?,
            elem,
            width,
            rate: parse_rate(&get("rate")?)?,
            channels,
            unit: get("unit").unwrap_or_default(),
            doc: get("doc").unwrap_or_default(),
        })
    }
}

/// `num/den` as a rate, checked.
pub fn parse_rate(text: &str) -> Result<(u64, u64), String> {
    let bad = || format!("rate `{text}` is not `num/den` hertz");
    let (n, d) = text.split_once('/').ok_or_else(bad)?;
    let (n, d) = (n.parse().map_err(|_| bad())?, d.parse().map_err(|_| bad())?);
    Rate::new(n, d).map_err(|e| format!("rate `{text}`: {e}"))?;
    Ok((n, d))
}

/// One input of a recorded component, as declared.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputInfo {
    pub name: String,
    pub elem: ElemType,
    pub width: usize,
    /// A `window` input (every sample since the last tick) rather than one value per tick.
    pub window: bool,
    pub required: bool,
}

/// One recorded component.
#[derive(Clone, Debug, PartialEq)]
pub struct ComponentInfo {
    pub id: String,
    pub kind: String,
    pub rate: (u64, u64),
    pub inputs: Vec<InputInfo>,
}

impl ComponentInfo {
    /// Component `id` (of `kind`, ticking at `rate`) with the inputs of `ports`.
    pub fn of(id: &str, kind: &str, rate: Rate, ports: &PortList) -> ComponentInfo {
        let inputs = ports.inputs.iter().map(|i| InputInfo {
            name: i.name.clone(),
            elem: i.ty.elem,
            width: i.ty.width,
            window: i.mode == InputMode::Window,
            required: i.required,
        });
        ComponentInfo {
            id: id.into(),
            kind: kind.into(),
            rate: rate.fraction(),
            inputs: inputs.collect(),
        }
    }

    pub fn to_metadata(&self) -> BTreeMap<String, String> {
        let mut m = BTreeMap::new();
        m.insert("id".into(), self.id.clone());
        m.insert("kind".into(), self.kind.clone());
        m.insert("rate".into(), format!("{}/{}", self.rate.0, self.rate.1));
        m.insert(
            "inputs".into(),
            serde_json::to_string(&self.inputs).unwrap_or_else(|_| "[]".into()),
        );
        m
    }

    pub fn from_metadata(m: &BTreeMap<String, String>) -> Result<ComponentInfo, String> {
        let get = |k: &str| m.get(k).cloned().ok_or_else(|| format!("no `{k}`"));
        let inputs: Vec<InputInfo> =
            serde_json::from_str(&get("inputs")?).map_err(|e| format!("inputs: {e}"))?;
        if inputs.len() > 4096 || inputs.iter().any(|i| i.width == 0 || i.width > 4096) {
            return Err("more than 4096 inputs, or an input wider than 4096".into());
        }
        Ok(ComponentInfo {
            id: get("id")?,
            kind: get("kind")?,
            rate: parse_rate(&get("rate")?)?,
            inputs,
        })
    }
}

/// Writes the message of one sample into `out` (cleared first): `{"values":[…]}`.
pub fn encode_sample(out: &mut String, elem: ElemType, values: &[f64]) {
    use std::fmt::Write;
    out.clear();
    out.push_str("{\"values\":[");
    for (i, v) in values.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        match elem {
            ElemType::Bool => out.push_str(if *v != 0.0 { "true" } else { "false" }),
            // `{:?}` of an f64 is the shortest decimal that reads back to the same bits.
            ElemType::F64 => {
                let _ = write!(out, "{v:?}");
            }
        }
    }
    out.push_str("]}");
}

#[derive(Deserialize)]
struct Sample {
    values: Vec<serde_json::Value>,
}

/// The values of one message of a port of `width` channels, or why it is not one.
pub fn decode_sample(
    data: &[u8],
    elem: ElemType,
    width: usize,
    out: &mut Vec<f64>,
) -> Result<(), String> {
    let s: Sample = serde_json::from_slice(data).map_err(|e| format!("not a sample: {e}"))?;
    if s.values.len() != width {
        return Err(format!(
            "{} values where the port has {width}",
            s.values.len()
        ));
    }
    out.clear();
    for v in &s.values {
        let x = match (elem, v) {
            (ElemType::Bool, serde_json::Value::Bool(b)) => f64::from(u8::from(*b)),
            (ElemType::F64, serde_json::Value::Number(n)) => {
                n.as_f64()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| format!("`{n}` is not a finite number"))?
            }
            _ => return Err(format!("`{v}` is not a {elem}")),
        };
        out.push(x);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_read_back_to_the_same_bits() {
        let values = [
            0.1,
            -1e-300,
            1e300,
            std::f64::consts::PI,
            0.0,
            -0.0,
            5e-324,
            123456789.125,
        ];
        let mut text = String::new();
        encode_sample(&mut text, ElemType::F64, &values);
        let mut back = Vec::new();
        decode_sample(text.as_bytes(), ElemType::F64, values.len(), &mut back).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back), bits(&values));
        encode_sample(&mut text, ElemType::Bool, &[1.0, 0.0]);
        assert_eq!(text, r#"{"values":[true,false]}"#);
        decode_sample(text.as_bytes(), ElemType::Bool, 2, &mut back).unwrap();
        assert_eq!(back, [1.0, 0.0]);
    }

    #[test]
    fn a_message_that_does_not_fit_its_port_is_refused() {
        let mut out = Vec::new();
        let e = decode_sample(br#"{"values":[1,2]}"#, ElemType::F64, 3, &mut out).unwrap_err();
        assert_eq!(e, "2 values where the port has 3");
        assert!(decode_sample(br#"{"values":[true]}"#, ElemType::F64, 1, &mut out).is_err());
        assert!(decode_sample(b"garbage", ElemType::F64, 1, &mut out).is_err());
    }

    #[test]
    fn port_and_component_descriptions_round_trip_through_metadata() {
        let port = PortInfo {
            component: "subject".into(),
            kind: "source.simulated_arm_subject".into(),
            port: "emg".into(),
            elem: ElemType::F64,
            width: 2,
            rate: (1000, 1),
            channels: vec!["biceps".into(), "triceps".into()],
            unit: "V".into(),
            doc: "raw EMG".into(),
        };
        assert_eq!(PortInfo::from_metadata(&port.to_metadata()).unwrap(), port);
        assert_eq!(port.topic(), "/subject/emg");
        let c = ComponentInfo {
            id: "subject".into(),
            kind: "source.simulated_arm_subject".into(),
            rate: (30, 1),
            inputs: vec![InputInfo {
                name: "arm_q".into(),
                elem: ElemType::F64,
                width: 7,
                window: false,
                required: true,
            }],
        };
        assert_eq!(ComponentInfo::from_metadata(&c.to_metadata()).unwrap(), c);
        let mut wide = port.to_metadata();
        wide.insert("width".into(), "100000".into());
        assert!(PortInfo::from_metadata(&wide).is_err());
    }
}

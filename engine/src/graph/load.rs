//! TOML text → validated [`Graph`], collecting every error with its location.

use std::collections::HashMap;
use std::ops::Range;
use std::path::Path;
use std::sync::Arc;

use toml::Spanned;

use crate::graph::error::{GraphError, GraphErrors};
use crate::graph::hosts::{check_placement, load_hosts};
use crate::graph::model::{ComponentDecl, Graph, Link, PortRef};
use crate::graph::order::topological;
use crate::graph::raw::{RawComponent, RawGraph, RawInput, RawInputValue};
use crate::graph::source::{Location, SourceFile};
use crate::plan::Resample;
use crate::port::Ports;
use crate::registry::{edit_distance, KindError, Registry};
use crate::time::{Rate, Span};

/// Reads and validates the graph file at `path`.
pub fn load_file(path: &Path, registry: &Registry) -> Result<Graph, GraphErrors> {
    let text = std::fs::read_to_string(path).map_err(|source| GraphError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    load_str(&text, path, registry)
}

/// Validates graph `text`; `path` is used in messages and to resolve relative paths in params.
pub fn load_str(text: &str, path: &Path, registry: &Registry) -> Result<Graph, GraphErrors> {
    let source = SourceFile::new(path, text);
    let raw = parse(&source)?;
    Loader {
        source,
        registry,
        errors: Vec::new(),
    }
    .load(raw)
}

/// The graph as written, before any checking.
pub(crate) fn parse(source: &Arc<SourceFile>) -> Result<RawGraph, GraphError> {
    toml::from_str(&source.text).map_err(|e| {
        let at = source.location(e.span().unwrap_or(0..0));
        let message = e.message().trim().to_string();
        // toml reports both syntax and shape errors; shape ones come from serde and name fields.
        if message.contains("field") || message.contains("invalid type") {
            GraphError::Structure {
                at,
                message: structure_hint(&message),
            }
        } else {
            GraphError::Syntax { at, message }
        }
    })
}

fn structure_hint(message: &str) -> String {
    if message.contains("missing field `graph`") {
        format!("{message}; a graph file starts with a `[graph]` table naming the graph")
    } else if message.contains("unknown field") {
        format!("{message}; see graphs/README.md for the graph format")
    } else {
        message.to_string()
    }
}

struct Loader<'a> {
    source: Arc<SourceFile>,
    registry: &'a Registry,
    errors: Vec<GraphError>,
}

/// A component that passed its own checks, with its inputs still to resolve.
struct Pending {
    decl: ComponentDecl,
    inputs: Vec<(Spanned<String>, Spanned<RawInputValue>)>,
}

impl Loader<'_> {
    fn at(&self, span: Range<usize>) -> Location {
        self.source.location(span)
    }

    fn load(mut self, raw: RawGraph) -> Result<Graph, GraphErrors> {
        let header = raw.graph.get_ref();
        let duration = header
            .duration
            .as_ref()
            .and_then(|d| self.span_value("graph duration", d));
        let mut comps: Vec<(Spanned<String>, Spanned<RawComponent>)> =
            raw.components.into_iter().collect();
        comps.sort_by_key(|(id, _)| id.span().start);
        let hosts = load_hosts(raw.hosts, &self.source, &mut self.errors);
        let graph_span = raw.graph.span();
        check_placement(
            &header.name,
            graph_span,
            &comps,
            &hosts,
            &self.source,
            &mut self.errors,
        );

        let mut pending: Vec<Pending> = Vec::new();
        for (id, comp) in comps {
            if let Some(p) = self.component(id, comp) {
                pending.push(p);
            }
        }
        let index: HashMap<String, usize> = pending
            .iter()
            .enumerate()
            .map(|(i, p)| (p.decl.id.clone(), i))
            .collect();
        let decls: Vec<ComponentDecl> = pending.iter().map(|p| p.decl.clone()).collect();
        let mut links = Vec::new();
        for (ci, p) in pending.into_iter().enumerate() {
            let mut connected = vec![false; p.decl.ports.inputs.len()];
            for (port, value) in p.inputs {
                // An input whose link is wrong is reported for that, not also as unconnected.
                if let Some(i) = p.decl.ports.input_index(port.get_ref()) {
                    connected[i] = true;
                }
                if let Some(link) = self.link(ci, &decls, &index, &port, value) {
                    links.push(link);
                }
            }
            for (spec, ok) in p.decl.ports.inputs.iter().zip(&connected) {
                if spec.required && !ok {
                    self.errors.push(GraphError::UnconnectedInput {
                        at: p.decl.at.clone(),
                        component: p.decl.id.clone(),
                        input: spec.name.clone(),
                    });
                }
            }
        }
        let graph = Graph {
            name: header.name.clone(),
            description: header.description.clone(),
            duration,
            seed: header.seed.unwrap_or(0),
            source: self.source.clone(),
            components: decls,
            links,
            hosts,
        };
        if self.errors.is_empty() {
            if let Err(cycle) = topological(&graph) {
                let first = &graph.components[cycle[0]];
                self.errors.push(GraphError::AlgebraicLoop {
                    at: first.at.clone(),
                    cycle: cycle
                        .iter()
                        .map(|&i| graph.components[i].id.clone())
                        .collect(),
                });
            }
        }
        if self.errors.is_empty() {
            Ok(graph)
        } else {
            Err(GraphErrors(self.errors))
        }
    }

    fn span_value(&mut self, what: &str, text: &Spanned<String>) -> Option<Span> {
        match text.get_ref().parse::<Span>() {
            Ok(s) => Some(s),
            Err(e) => {
                self.errors.push(GraphError::BadTime {
                    at: self.at(text.span()),
                    what: what.into(),
                    value: text.get_ref().clone(),
                    reason: e.to_string(),
                });
                None
            }
        }
    }

    fn component(&mut self, id: Spanned<String>, comp: Spanned<RawComponent>) -> Option<Pending> {
        let at = self.at(id.span());
        let id_text = id.get_ref().clone();
        let comp = comp.into_inner();
        let kind = comp.kind.get_ref().clone();
        let rate = match comp.rate.get_ref().parse::<Rate>() {
            Ok(r) => Some(r),
            Err(e) => {
                self.errors.push(GraphError::BadTime {
                    at: self.at(comp.rate.span()),
                    what: format!("rate of `{id_text}`"),
                    value: comp.rate.get_ref().clone(),
                    reason: e.to_string(),
                });
                None
            }
        };
        let Some(entry) = self.registry.get(&kind) else {
            let suggestions = self
                .registry
                .similar(&kind)
                .into_iter()
                .map(String::from)
                .collect();
            self.errors.push(GraphError::UnknownKind {
                at: self.at(comp.kind.span()),
                component: id_text,
                kind,
                suggestions,
            });
            return None;
        };
        let key_spans: Vec<(String, Range<usize>)> = comp
            .params
            .keys()
            .map(|k| (k.get_ref().clone(), k.span()))
            .collect();
        let params: toml::Table = comp
            .params
            .into_iter()
            .map(|(k, v)| (k.into_inner(), v))
            .collect();
        let ports: Ports = match entry.ports(&params) {
            Ok(p) => p,
            Err(KindError::Params(e)) => {
                // Point at the offending key when it is written in the file; else at the component.
                let top = e.path.split(['.', '[']).next().unwrap_or("").to_string();
                let unknown = e
                    .message
                    .strip_prefix("unknown field `")
                    .and_then(|m| m.split('`').next());
                let key = unknown.unwrap_or(&top);
                let at = key_spans
                    .iter()
                    .find(|(k, _)| k == key)
                    .map(|(_, s)| self.at(s.clone()))
                    .unwrap_or_else(|| at.clone());
                let path = if unknown.is_some() {
                    String::new()
                } else {
                    e.path.clone()
                };
                self.errors.push(GraphError::BadParam {
                    at,
                    component: id_text,
                    kind,
                    path,
                    message: e.message,
                });
                return None;
            }
            Err(KindError::Build(e)) => {
                self.errors.push(GraphError::InvalidParams {
                    at,
                    component: id_text,
                    kind,
                    message: e.to_string(),
                });
                return None;
            }
        };
        let decl = ComponentDecl {
            id: id_text,
            kind,
            rate: rate?,
            params,
            ports,
            group: comp.group.map(|g| g.into_inner()),
            host: comp.host.map(|h| h.into_inner()),
            doc: comp.doc,
            at,
        };
        Some(Pending {
            decl,
            inputs: comp.inputs.into_iter().collect(),
        })
    }

    fn link(
        &mut self,
        ci: usize,
        decls: &[ComponentDecl],
        index: &HashMap<String, usize>,
        port: &Spanned<String>,
        value: Spanned<RawInputValue>,
    ) -> Option<Link> {
        let consumer = &decls[ci];
        let at = self.at(port.span());
        let value_at = self.at(value.span());
        let Some(to_port) = consumer.ports.input_index(port.get_ref()) else {
            self.errors.push(GraphError::UnknownInput {
                at,
                component: consumer.id.clone(),
                port: port.get_ref().clone(),
                available: consumer
                    .ports
                    .inputs
                    .iter()
                    .map(|p| p.name.clone())
                    .collect(),
            });
            return None;
        };
        let input_name = format!("{}.{}", consumer.id, port.get_ref());
        let raw: RawInput = match value.into_inner() {
            RawInputValue::Short(s) => RawInput {
                from: Spanned::new(0..0, s),
                resample: None,
                max_age: None,
                feedback: false,
            },
            RawInputValue::Full(r) => r,
        };
        // The short form has no span of its own; fall back to the input's.
        let here = |s: Range<usize>| {
            if s.is_empty() {
                value_at.clone()
            } else {
                self.at(s)
            }
        };
        let from_at = here(raw.from.span());
        let Some((target, out_name)) = raw.from.get_ref().split_once('.') else {
            self.errors.push(GraphError::BadReference {
                at: from_at,
                component: consumer.id.clone(),
                input: port.get_ref().clone(),
                text: raw.from.get_ref().clone(),
            });
            return None;
        };
        let Some(&pi) = index.get(target) else {
            if self.already_reported(target) {
                return None;
            }
            let suggestions = decls
                .iter()
                .filter(|d| edit_distance(&d.id, target) <= 2)
                .map(|d| d.id.clone())
                .collect();
            self.errors.push(GraphError::UnknownComponent {
                at: from_at,
                component: consumer.id.clone(),
                input: port.get_ref().clone(),
                target: target.into(),
                suggestions,
            });
            return None;
        };
        let producer = &decls[pi];
        let Some(from_port) = producer.ports.output_index(out_name) else {
            self.errors.push(GraphError::UnknownOutput {
                at: from_at,
                component: producer.id.clone(),
                port: out_name.into(),
                available: producer
                    .ports
                    .outputs
                    .iter()
                    .map(|p| p.name.clone())
                    .collect(),
            });
            return None;
        };
        let (from_ty, to_spec) = (
            producer.ports.outputs[from_port].ty,
            &consumer.ports.inputs[to_port],
        );
        if from_ty != to_spec.ty {
            self.errors.push(GraphError::TypeMismatch {
                at: from_at,
                from: raw.from.get_ref().clone(),
                to: input_name,
                from_ty,
                to_ty: to_spec.ty,
            });
            return None;
        }
        let resample = match &raw.resample {
            None => None,
            Some(text) => match text.get_ref().parse::<Resample>() {
                Ok(policy) => {
                    if let Some(reason) = policy.incompatibility(to_spec.ty.elem, to_spec.mode) {
                        self.errors.push(GraphError::IncompatibleResample {
                            at: here(text.span()),
                            input: input_name,
                            policy: policy.to_string(),
                            reason: reason.into(),
                        });
                        return None;
                    }
                    Some(policy)
                }
                Err(()) => {
                    self.errors.push(GraphError::UnknownResample {
                        at: here(text.span()),
                        input: input_name,
                        value: text.get_ref().clone(),
                    });
                    return None;
                }
            },
        };
        let max_age = match &raw.max_age {
            None => None,
            Some(text) => Some(self.span_value(&format!("max_age of `{input_name}`"), text)?),
        };
        Some(Link {
            from: PortRef {
                component: pi,
                port: from_port,
            },
            to: PortRef {
                component: ci,
                port: to_port,
            },
            resample,
            max_age,
            feedback: raw.feedback,
            at,
        })
    }

    /// Whether `target` is a component of the file that failed its own checks (so a link to it is not
    /// reported again as a link to an unknown component).
    fn already_reported(&self, target: &str) -> bool {
        self.errors.iter().any(|e| match e {
            GraphError::UnknownKind { component, .. }
            | GraphError::BadParam { component, .. }
            | GraphError::InvalidParams { component, .. } => component == target,
            GraphError::BadTime { what, .. } => what == &format!("rate of `{target}`"),
            _ => false,
        })
    }
}

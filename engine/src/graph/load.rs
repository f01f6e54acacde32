//! TOML text → validated [`Graph`], collecting every error with its location: the header, the hosts,
//! each component's kind, rate and params (checked by its kind, which declares its ports), then the
//! links ([`super::link`]) and the execution order.

use std::path::Path;
use std::sync::Arc;

use toml::Spanned;

use crate::component::BuildError;
use crate::graph::error::{GraphError, GraphErrors};
use crate::graph::hosts::{check_placement, load_hosts};
use crate::graph::link::{Links, PendingInputs};
use crate::graph::model::{ComponentDecl, Graph};
use crate::graph::names;
use crate::graph::order::topological;
use crate::graph::overrides::{self, ParamOverride};
use crate::graph::raw::{RawComponent, RawGraph};
use crate::graph::source::{KeyPath, Location, SourceFile};
use crate::registry::{Declared, KindEntry, KindError, Registry};
use crate::time::{Rate, Span};

/// How strictly a graph is loaded.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct LoadOptions {
    /// Leave required inputs unconnected (a harness feeds them) instead of refusing them.
    pub open_inputs: bool,
}

/// Reads and validates the graph file at `path`.
pub fn load_file(path: &Path, registry: &Registry) -> Result<Graph, GraphErrors> {
    let text = read(path)?;
    load_str(&text, path, registry)
}

pub(crate) fn read(path: &Path) -> Result<String, GraphErrors> {
    std::fs::read_to_string(path).map_err(|source| {
        GraphErrors::from(GraphError::Io {
            path: path.to_path_buf(),
            source,
        })
    })
}

/// Validates graph `text`; `path` is used in messages and to resolve relative paths in params.
pub fn load_str(text: &str, path: &Path, registry: &Registry) -> Result<Graph, GraphErrors> {
    load_with(text, path, registry, LoadOptions::default())
}

pub(crate) fn load_with(
    text: &str,
    path: &Path,
    registry: &Registry,
    options: LoadOptions,
) -> Result<Graph, GraphErrors> {
    let source = SourceFile::new(path, text);
    let raw = parse(&source)?;
    load_raw(source, raw, registry, options, &[])
}

/// Validates a graph already parsed from `source`.
pub(crate) fn load_raw(
    source: Arc<SourceFile>,
    mut raw: RawGraph,
    registry: &Registry,
    options: LoadOptions,
    overrides: &[ParamOverride],
) -> Result<Graph, GraphErrors> {
    let errors = overrides::apply(&mut raw, overrides);
    Loader {
        source,
        registry,
        errors,
        overrides,
    }
    .load(raw, options)
}

/// The graph as written, before any checking.
pub(crate) fn parse(source: &Arc<SourceFile>) -> Result<RawGraph, GraphErrors> {
    toml::from_str(&source.text).map_err(|e| {
        let at = source.location(e.span().unwrap_or(0..0));
        let message = e.message().trim().to_string();
        // toml reports both syntax and shape errors; shape ones come from serde and name fields.
        let error = if message.contains("field") || message.contains("invalid type") {
            GraphError::Structure {
                at,
                message: structure_hint(&message),
            }
        } else {
            GraphError::Syntax { at, message }
        };
        GraphErrors::from(error)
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

pub(crate) struct Loader<'a> {
    pub source: Arc<SourceFile>,
    registry: &'a Registry,
    pub errors: Vec<GraphError>,
    /// `--set` overrides already written into the params: errors in them are reported at the flag.
    overrides: &'a [ParamOverride],
}

impl Loader<'_> {
    fn load(mut self, raw: RawGraph, options: LoadOptions) -> Result<Graph, GraphErrors> {
        let header_span = raw.graph.span();
        let header = raw.graph.into_inner();
        let duration = header
            .duration
            .as_ref()
            .and_then(|d| self.span_value("graph duration", d));
        let graph_name = Spanned::new(header_span, header.name.clone());
        names::check(&self.source, "graph name", &graph_name, &mut self.errors);
        for host in raw.hosts.keys() {
            names::check(&self.source, "host name", host, &mut self.errors);
        }
        let hosts = load_hosts(raw.hosts, &self.source);
        let mut comps: Vec<(Spanned<String>, Spanned<RawComponent>)> = raw
            .components
            .into_iter()
            .filter(|(id, c)| {
                names::check_component(&self.source, id, c.get_ref(), &mut self.errors)
            })
            .collect();
        comps.sort_by_key(|(id, _)| id.span().start);
        check_placement(&comps, &hosts, &self.source, &mut self.errors);

        let mut components = Vec::new();
        let mut pending = Vec::new();
        for (id, comp) in comps {
            if let Some((decl, inputs)) = self.component(id, comp.into_inner()) {
                components.push(decl);
                pending.push(inputs);
            }
        }
        let Links { links, open_inputs } =
            Links::resolve(&mut self, &components, pending, options.open_inputs);
        let mut graph = Graph {
            name: header.name,
            description: header.description,
            duration,
            seed: header.seed.unwrap_or(0),
            source: self.source.clone(),
            components,
            links,
            hosts,
            order: Vec::new(),
            open_inputs,
        };
        if self.errors.is_empty() {
            match topological(&graph) {
                Ok(order) => graph.order = order,
                Err(cycle) => self.errors.push(GraphError::AlgebraicLoop {
                    at: graph.components[cycle[0]].at.clone(),
                    cycle: cycle
                        .iter()
                        .map(|&i| graph.components[i].id.clone())
                        .collect(),
                }),
            }
        }
        if self.errors.is_empty() {
            Ok(graph)
        } else {
            Err(GraphErrors(self.errors))
        }
    }

    pub fn at(&self, span: std::ops::Range<usize>) -> Location {
        self.source.location(span)
    }

    pub fn span_value(&mut self, what: &str, text: &Spanned<String>) -> Option<Span> {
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

    /// One component checked by its kind, with its inputs still to resolve; `None` (and the errors
    /// recorded) when its rate, kind or params are wrong.
    fn component(
        &mut self,
        id: Spanned<String>,
        comp: RawComponent,
    ) -> Option<(ComponentDecl, PendingInputs)> {
        let at = self.at(id.span());
        let id = id.into_inner();
        let rate = self.rate(&id, &comp.rate);
        let kind = self.kind(&id, &comp.kind)?;
        let declared = self.declare(&id, &at, &kind, rate?, comp.params)?;
        let group = comp.group.map(Spanned::into_inner);
        let decl = ComponentDecl {
            kind: comp.kind.into_inner(),
            rate: rate?,
            declared,
            group: group.or_else(|| kind.own_thread.then(|| own_group(&id))),
            host: comp.host.map(Spanned::into_inner),
            doc: comp.doc,
            at,
            id,
        };
        Some((decl, comp.inputs.into_iter().collect()))
    }

    fn rate(&mut self, id: &str, rate: &Spanned<String>) -> Option<Rate> {
        match rate.get_ref().parse::<Rate>() {
            Ok(r) => Some(r),
            Err(e) => {
                self.errors.push(GraphError::BadTime {
                    at: self.at(rate.span()),
                    what: format!("rate of `{id}`"),
                    value: rate.get_ref().clone(),
                    reason: e.to_string(),
                });
                None
            }
        }
    }

    fn kind(&mut self, id: &str, kind: &Spanned<String>) -> Option<Arc<KindEntry>> {
        let found = self.registry.get(kind.get_ref()).cloned();
        if found.is_none() {
            let suggestions = self
                .registry
                .similar(kind.get_ref())
                .into_iter()
                .map(String::from)
                .collect();
            self.errors.push(GraphError::UnknownKind {
                at: self.at(kind.span()),
                component: id.into(),
                kind: kind.get_ref().clone(),
                suggestions,
            });
        }
        found
    }

    /// The kind's check of the params at `rate`; a refused param is reported at its key.
    fn declare(
        &mut self,
        id: &str,
        at: &Location,
        entry: &Arc<KindEntry>,
        rate: Rate,
        params: toml::Table,
    ) -> Option<Declared> {
        let base_dir = self.source.dir().to_path_buf();
        let error = match entry.declare(params, id, rate, &base_dir) {
            Ok(declared) => return Some(declared),
            Err(e) => e,
        };
        let key = |path: &str| {
            if let Some(o) = self.overrides.iter().find(|o| o.covers(id, path)) {
                return o.location();
            }
            let mut steps = vec![
                KeyPath::Key("components"),
                KeyPath::Key(id),
                KeyPath::Key("params"),
            ];
            steps.extend(KeyPath::parse_dotted(path));
            self.source.locate(&steps, at)
        };
        let (component, kind) = (id.to_string(), entry.kind.clone());
        self.errors.push(match error {
            KindError::Params(e) => {
                // An unknown field is pointed at itself; any other error at the field it names.
                let unknown = e
                    .message
                    .strip_prefix("unknown field `")
                    .and_then(|m| m.split('`').next());
                let at = match unknown {
                    Some(field) if e.path.is_empty() => key(field),
                    Some(field) => key(&format!("{}.{field}", e.path)),
                    None => key(&e.path),
                };
                GraphError::BadParam {
                    at,
                    component,
                    kind,
                    path: if unknown.is_some() {
                        String::new()
                    } else {
                        e.path
                    },
                    message: e.message,
                }
            }
            KindError::Build(BuildError::InvalidParam { param, reason }) => {
                GraphError::InvalidParams {
                    at: key(&param),
                    component,
                    kind,
                    message: format!("param `{param}` {reason}"),
                }
            }
            other => GraphError::InvalidParams {
                at: at.clone(),
                component,
                kind,
                message: other.to_string(),
            },
        });
        None
    }

    /// Whether `target` is a component of the file that failed its own checks (so a link to it is not
    /// reported again as a link to an unknown component).
    pub fn already_reported(&self, target: &str) -> bool {
        self.errors.iter().any(|e| match e {
            GraphError::UnknownKind { component, .. }
            | GraphError::BadParam { component, .. }
            | GraphError::InvalidParams { component, .. } => component == target,
            GraphError::BadTime { what, .. } => what == &format!("rate of `{target}`"),
            _ => false,
        })
    }
}

/// The group of a component whose kind asks for a thread of its own ([`KindEntry::own_thread`]) and
/// that the graph puts in no group: `own:<id>`, which no other component shares unless a graph names
/// it on purpose.
pub(crate) fn own_group(id: &str) -> String {
    format!("own:{id}")
}

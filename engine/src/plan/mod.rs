//! Stage 2: a validated graph → what to run where: execution order, a resampler and buffer size for every
//! link, and which scheduler thread runs each component. `Plan::from_graph` runs nothing.

mod resample;

pub use resample::Resample;

use crate::graph::{order::topological, Graph, GraphError};
use crate::time::Span;

/// Extra ring slots on links between threads, which may deliver in bursts.
const CROSS_THREAD_SLACK: usize = 64;

#[derive(Clone, Debug)]
pub struct PlannedLink {
    /// Index into `graph.links`.
    pub link: usize,
    pub policy: Resample,
    /// True when the policy was chosen by the engine, not named in the graph.
    pub defaulted: bool,
    pub producer_period: Span,
    /// Ring capacity on the consumer side; also the block size of a window input.
    pub capacity: usize,
    /// Producer and consumer are on different scheduler threads.
    pub cross_thread: bool,
}

/// Components run by one scheduler thread, in execution order.
#[derive(Clone, Debug)]
pub struct Group {
    /// `None` is the main scheduler thread.
    pub name: Option<String>,
    pub members: Vec<usize>,
}

#[derive(Clone, Debug)]
pub struct Plan {
    /// All components in execution order (producers before consumers within an instant).
    pub order: Vec<usize>,
    pub links: Vec<PlannedLink>,
    pub groups: Vec<Group>,
}

impl Plan {
    pub fn from_graph(graph: &Graph) -> Result<Plan, GraphError> {
        let order = topological(graph).map_err(|cycle| GraphError::AlgebraicLoop {
            at: graph.components[cycle[0]].at.clone(),
            cycle: cycle
                .iter()
                .map(|&i| graph.components[i].id.clone())
                .collect(),
        })?;
        let mut groups: Vec<Group> = Vec::new();
        for &ci in &order {
            let name = graph.components[ci].group.clone();
            match groups.iter_mut().find(|g| g.name == name) {
                Some(g) => g.members.push(ci),
                None => groups.push(Group {
                    name,
                    members: vec![ci],
                }),
            }
        }
        // The main thread's group first.
        groups.sort_by_key(|g| g.name.is_some());
        let links = graph
            .links
            .iter()
            .enumerate()
            .map(|(li, l)| {
                let (p, c) = (
                    &graph.components[l.from.component],
                    &graph.components[l.to.component],
                );
                let spec = &c.ports.inputs[l.to.port];
                let policy = l
                    .resample
                    .unwrap_or_else(|| Resample::default_for(p.rate, c.rate, spec.ty, spec.mode));
                let cross_thread = p.group != c.group;
                let per_tick = p.rate.max_ticks_per_period_of(c.rate);
                let capacity = per_tick + 4 + if cross_thread { CROSS_THREAD_SLACK } else { 0 };
                PlannedLink {
                    link: li,
                    policy,
                    defaulted: l.resample.is_none(),
                    producer_period: p.rate.period(),
                    capacity,
                    cross_thread,
                }
            })
            .collect();
        Ok(Plan {
            order,
            links,
            groups,
        })
    }

    /// The planned link feeding input `port` of component `component`, if connected.
    pub fn link_into(&self, graph: &Graph, component: usize, port: usize) -> Option<&PlannedLink> {
        self.links.iter().find(|pl| {
            let l = &graph.links[pl.link];
            l.to.component == component && l.to.port == port
        })
    }
}

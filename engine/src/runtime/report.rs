//! What a run reports when it ends.

use std::fmt::Write as _;
use std::time::Duration;

use crate::runtime::partition::{Feed, Partition};
use crate::stats::Percentiles;
use crate::time::ClockMode;
use crate::time::{Rate, Span};

#[derive(Clone, Debug)]
pub struct ComponentReport {
    pub id: String,
    pub kind: String,
    pub rate: Rate,
    pub thread: String,
    pub steps: u64,
    pub step_ns: Percentiles,
    /// Wall clock only.
    pub lateness_ns: Percentiles,
    pub overruns: u64,
    pub rejected: u64,
    /// Samples lost on the component's inputs (ring overwritten before a mean/window read them).
    pub lost: u64,
    /// Samples dropped on its inputs because their stamp was not after the previous one.
    pub out_of_order: u64,
}

#[derive(Clone, Debug)]
pub struct RunReport {
    pub graph: String,
    pub clock: ClockMode,
    pub simulated: Span,
    /// How long the run took, starting and stopping its components included.
    pub wall: Duration,
    /// How long the tick loops ran: the longest of the scheduler threads', each from its first tick
    /// to its last, without starting or stopping the components (what a step costs is this over the
    /// steps).
    pub loop_wall: Duration,
    pub components: Vec<ComponentReport>,
    /// The run was stopped on request ([`StopHandle`](super::StopHandle)) before its duration ended.
    pub stopped_early: bool,
}

/// How far a wall-clock run may fall behind and still be called on time ([`RunReport::missed`]).
#[derive(Clone, Copy, Debug)]
pub struct WallLimits {
    /// The largest share of a component's steps, 0…1, that may overrun their period.
    pub max_overrun_share: f64,
    /// The largest lateness of a tick a component may see.
    pub max_lateness: Span,
}

impl Default for WallLimits {
    /// 1 % of the steps, and 10 ms: a control loop later than that has lost its timing.
    fn default() -> WallLimits {
        WallLimits {
            max_overrun_share: 0.01,
            max_lateness: Span(10_000_000),
        }
    }
}

impl RunReport {
    pub(crate) fn collect(
        graph: String,
        clock: ClockMode,
        simulated: Span,
        wall: Duration,
        partitions: &[Partition],
    ) -> RunReport {
        let mut components = Vec::new();
        for p in partitions {
            for (n, about) in p.nodes.iter().zip(&p.about) {
                let feeds = p.signals.feeds[n.inputs()].iter().filter_map(|f| match f {
                    Feed::Ring(ring) => Some(ring),
                    Feed::Direct { .. } | Feed::Unconnected => None,
                });
                components.push(ComponentReport {
                    id: about.id.clone(),
                    kind: about.kind.clone(),
                    rate: n.clock.rate(),
                    thread: p.name.clone().unwrap_or_else(|| "main".into()),
                    steps: n.steps(about),
                    step_ns: about
                        .stats
                        .step_ns
                        .as_deref()
                        .map(Percentiles::of)
                        .unwrap_or_default(),
                    lateness_ns: about
                        .stats
                        .lateness_ns
                        .as_deref()
                        .map(Percentiles::of)
                        .unwrap_or_default(),
                    overruns: about.stats.overruns,
                    rejected: about.stats.rejected,
                    lost: feeds.clone().map(|f| f.reader.lost).sum(),
                    out_of_order: feeds
                        .map(|f| p.signals.buffers[f.buffer].out_of_order)
                        .sum(),
                });
            }
        }
        let loop_wall = partitions
            .iter()
            .map(|p| p.loop_wall)
            .max()
            .unwrap_or_default();
        RunReport {
            graph,
            clock,
            simulated,
            wall,
            loop_wall,
            components,
            stopped_early: false,
        }
    }

    /// In a wall-clock run, one line per component that fell behind `limits` (none in sim clock, whose
    /// ticks have no deadline).
    pub fn missed(&self, limits: &WallLimits) -> Vec<String> {
        if self.clock != ClockMode::Wall {
            return Vec::new();
        }
        self.components
            .iter()
            .filter_map(|c| {
                let share = c.overruns as f64 / c.steps.max(1) as f64;
                let late = c.lateness_ns.max;
                let over = share > limits.max_overrun_share;
                let too_late = late > limits.max_lateness.as_nanos();
                (over || too_late).then(|| {
                    format!(
                        "component `{}` missed its deadlines: {} of {} steps overran their period ({:.1} %, limit {:.1} %), the latest tick started {} late (limit {})",
                        c.id,
                        c.overruns,
                        c.steps,
                        100.0 * share,
                        100.0 * limits.max_overrun_share,
                        us(late),
                        us(limits.max_lateness.as_nanos())
                    )
                })
            })
            .collect()
    }

    /// Simulated time over wall time.
    pub fn speedup(&self) -> f64 {
        self.simulated.as_secs_f64() / self.wall.as_secs_f64().max(1e-9)
    }

    /// The summary table `myoflow run` prints.
    pub fn table(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "graph `{}`: {}{:.3} s simulated in {:.3} s wall ({:.1}x real time, {} clock)",
            self.graph,
            if self.stopped_early {
                "stopped on request after "
            } else {
                ""
            },
            self.simulated.as_secs_f64(),
            self.wall.as_secs_f64(),
            self.speedup(),
            match self.clock {
                ClockMode::Sim => "sim",
                ClockMode::Wall => "wall",
            }
        );
        let wall = self.clock == ClockMode::Wall;
        let mut header = vec![
            "component",
            "kind",
            "rate",
            "steps",
            "step mean",
            "step p99",
            "step max",
        ];
        if wall {
            header.extend(["late p50", "late p99", "late max", "overruns"]);
        }
        header.push("dropped");
        let rows = self.components.iter().map(|c| {
            let mut row = vec![
                c.id.clone(),
                c.kind.clone(),
                c.rate.to_string(),
                c.steps.to_string(),
                us(c.step_ns.mean as u64),
                us(c.step_ns.p99),
                us(c.step_ns.max),
            ];
            if wall {
                let l = c.lateness_ns;
                row.extend([us(l.p50), us(l.p99), us(l.max), c.overruns.to_string()]);
            }
            row.push((c.rejected + c.lost + c.out_of_order).to_string());
            row
        });
        s += &text_table(&header, rows, 2);
        if !wall {
            let _ = writeln!(
                s,
                "(sim clock: step times measured on a random one in {} ticks; dropped = rejected NaN/invalid outputs + lost + out-of-order input samples)",
                crate::runtime::partition::SIM_TIMING_MEAN_GAP
            );
        }
        s
    }
}

/// A plain text table: a header line, then one line per row, columns aligned (left for the first
/// `left` columns, right for the rest, where the numbers are), no borders.
pub fn text_table(
    header: &[&str],
    rows: impl IntoIterator<Item = Vec<String>>,
    left: usize,
) -> String {
    use comfy_table::{presets::NOTHING, CellAlignment, ContentArrangement, Table};
    let mut table = Table::new();
    table
        .load_preset(NOTHING)
        .set_content_arrangement(ContentArrangement::Disabled)
        .set_header(header.iter().copied());
    for row in rows {
        table.add_row(row);
    }
    for (k, column) in table.column_iter_mut().enumerate() {
        column.set_padding((0, 1));
        if k >= left {
            column.set_cell_alignment(CellAlignment::Right);
        }
    }
    let mut text: String = table
        .lines()
        .map(|l| l.trim_end().to_string() + "\n")
        .collect();
    if text.is_empty() {
        text.push('\n');
    }
    text
}

/// A duration for the table: microseconds, or milliseconds from 1 ms on.
fn us(ns: u64) -> String {
    if ns >= 1_000_000 {
        format!("{:.2} ms", ns as f64 / 1e6)
    } else {
        format!("{:.2} us", ns as f64 / 1000.0)
    }
}

//! `sink.exo_scorer`: the power-assist experiment's report, phase by phase — how closely the hand
//! followed the path the wearer intended, how hard the wearer's muscles worked for it, which control
//! mode the robot was in, and every safety event (Hayashi, Kiguchi & Dubey, section 5 and issue 10's
//! table).

use std::fmt::Write as _;

use myoflow_engine::{
    BoolInput, BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext,
    Input, Output, StepContext,
};

use crate::shared::report::{Report, Rows, ScorerParams};
use table::{Accumulator, PhaseRow};

pub mod table;

/// Scores each phase of `source.exo_wearer`'s task (its `phase` output: 0 rest, 2k − 1 the move to
/// waypoint k, 2k the hold there). Over each phase:
/// - **hand path**: the distance between the hand point (`hand`, the driver's `hand_pose`) and the
///   intended one (`intended_hand`, the wearer's), RMS and largest, m (mm in the table);
/// - **muscle effort**: the time mean of eq. 1's normalised features (fractions of MVC), averaged over
///   the 16 channels and for ch. 12 alone (extensor carpi ulnaris, the channel of the paper's Fig. 8);
/// - **control mode**: the share of ticks fully in EMG mode (`emg_share` α = 1), fully in F/T mode
///   (α = 0), the rest blending;
/// - **motor torque**: the RMS over the phase of the 7 motor torques' Euclidean norm, N·m (`motor_torque`);
/// - **safety events**: the growth over the phase of the driver's `safety` counts (stale ticks,
///   refused, clamped commands, e-stop presses) and the monitor's `counts` (torque-limit hits,
///   velocity-limit hits, non-finite inputs refused, stale ticks), and the ticks any robot joint
///   pressed on its stopper (`at_stopper`).
///
/// Ports (all read at the scorer's rate, the driver's 1 kHz in `graphs/exo_assist.toml`):
/// - in `phase` (f64 × 2: phase, waypoint index): the wearer's task phase;
/// - in `intended_hand`, `hand` (f64 × 12: x, y, z m, r11…r33): intended and actual hand frames in Σ₀;
/// - in `features` (f64 × 16, fractions of MVC): eq. 1's features, ch. 1…16 of Table 1;
/// - in `emg_share` (f64 × 1): `controller.mode_switch`'s α;
/// - in `motor_torque` (f64 × 7, N·m): the torques the motors applied;
/// - in `driver_safety` (f64 × 4): `driver.exo_sim`'s `safety` running counts;
/// - in `monitor_counts` (f64 × 4): `controller.safety_monitor`'s `counts` running counts;
/// - in `at_stopper` (bool × 7): `driver.exo_sim`'s stopper contacts;
/// - in `emg_stale` (bool × 1, optional): `controller.mode_switch`'s `emg_stale` — when connected the
///   table says, per phase, how many ticks the EMG side was stale (the acquisition host stopped or
///   lost, `graphs/exo_assist_two_host.toml`) and that the controller ran in F/T mode meanwhile;
/// - out `phase` (f64 × 21, on the tick a phase ends, channels named by [`table::PHASE_COLUMNS`]).
///
/// At `stop` the table (Markdown, with a run summary) goes to `table_path` (relative to the graph's
/// directory, written atomically) and, with `print = true`, to standard output. Choices: a phase ends
/// when the label changes (a label seen again later starts a new row; link `phase` with
/// `resample = "latest"`, an interpolated label would make phases of its own); ticks before every
/// input has a sample are not scored, but the safety events counted meanwhile go to the first phase; a non-finite hand distance or feature (never expected from the shipped
/// components) is counted in the row's `non_finite_samples` instead of poisoning its means; at most
/// `max_trials` phases are kept (allocated at build time, at most
/// [`MAX_TRIALS`](crate::shared::report::MAX_TRIALS)).
pub struct ExoScorer {
    ports: ExoScorerPorts,
    rows: Rows<PhaseRow>,
    current: Option<Accumulator>,
    report: Report,
    /// A phase has begun.
    started: bool,
    /// `emg_stale` is connected: the table reports it.
    reports_staleness: bool,
}

pub type ExoScorerParams = ScorerParams;

#[derive(Clone, Copy, Debug)]
pub struct ExoScorerPorts {
    phase: Input,
    intended_hand: Input,
    hand: Input,
    features: Input,
    emg_share: Input,
    motor_torque: Input,
    driver_safety: Input,
    monitor_counts: Input,
    at_stopper: BoolInput,
    emg_stale: BoolInput,
    out: Output,
}

impl ComponentKind for ExoScorer {
    type Params = ExoScorerParams;
    type Ports = ExoScorerPorts;
    const KIND: &'static str = "sink.exo_scorer";
    const DOC: &'static str =
        "Scores each task phase of the power-assist experiment: hand-path error, muscle effort, EMG/F-T mode share, safety events; prints the table.";

    fn declare(
        p: &ExoScorerParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<ExoScorerPorts, BuildError> {
        p.check(cx)?;
        Ok(ExoScorerPorts {
            phase: cx.input("phase", 2, "the wearer's task phase and waypoint index"),
            intended_hand: cx.input(
                "intended_hand",
                12,
                "the intended hand frame (x, y, z m, R)",
            ),
            hand: cx.input("hand", 12, "the actual hand frame (x, y, z m, R)"),
            features: cx.input("features", 16, "eq. 1's features, fractions of MVC"),
            emg_share: cx.input("emg_share", 1, "the mode switch's EMG share α"),
            motor_torque: cx.input("motor_torque", 7, "the motors' torques, N·m"),
            driver_safety: cx.input("driver_safety", 4, "the driver's safety counts"),
            monitor_counts: cx.input("monitor_counts", 4, "the safety monitor's counts"),
            at_stopper: cx.bool_input("at_stopper", 7, "robot joints on a stopper"),
            emg_stale: cx.optional_bool_input("emg_stale", 1, "the EMG side is stale"),
            out: cx.named_output("phase", &table::PHASE_COLUMNS, "one phase's scores"),
        })
    }

    fn build(
        p: &ExoScorerParams,
        ports: ExoScorerPorts,
        env: &BuildEnv,
    ) -> Result<Self, BuildError> {
        Ok(ExoScorer {
            ports,
            rows: p.rows(),
            current: None,
            report: p.report(env),
            started: false,
            reports_staleness: false,
        })
    }
}

impl ExoScorer {
    /// The phases scored so far.
    pub fn rows(&self) -> &[PhaseRow] {
        self.rows.as_slice()
    }

    /// The running counts of driver and monitor, in [`table::Counts`] order.
    fn counts(&self, ctx: &StepContext<'_>) -> [f64; 8] {
        let (d, m) = (
            ctx.read(self.ports.driver_safety),
            ctx.read(self.ports.monitor_counts),
        );
        [d[0], d[1], d[2], d[3], m[0], m[1], m[2], m[3]]
    }
}

impl Component for ExoScorer {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let ports = self.ports;
        let inputs = [
            ports.phase,
            ports.intended_hand,
            ports.hand,
            ports.features,
            ports.emg_share,
            ports.motor_torque,
            ports.driver_safety,
            ports.monitor_counts,
        ];
        if inputs.iter().any(|&i| ctx.stamp(i).is_none()) || ctx.stamp(ports.at_stopper).is_none() {
            ctx.skip(ports.out);
            return Ok(());
        }
        self.reports_staleness = ctx.is_connected(ports.emg_stale);
        let label = ctx.read(ports.phase);
        let (phase, index) = (label[0], label[1]);
        let now_s = ctx.now().as_secs_f64();
        let counts = self.counts(ctx);
        let mut finished = None;
        if self.current.as_ref().is_some_and(|a| a.phase != phase) {
            finished = self.current.take().map(|a| a.finish(now_s, counts));
        }
        // The first phase counts the events from the start of the run (a stale tick before every
        // input arrived is still an event), the others from where the previous one ended.
        let baseline = if self.started { counts } else { [0.0; 8] };
        self.started = true;
        let current = self
            .current
            .get_or_insert_with(|| Accumulator::new(phase, index, now_s, baseline));
        let stopper = (0..7).any(|j| ctx.read_bool(ports.at_stopper, j));
        current.add(
            table::hand_distance(ctx.read(ports.hand), ctx.read(ports.intended_hand)),
            ctx.read(ports.features),
            ctx.scalar(ports.emg_share),
            ctx.read(ports.motor_torque),
            stopper,
        );
        if ctx.is_connected(ports.emg_stale)
            && ctx.stamp(ports.emg_stale).is_some()
            && ctx.read_bool(ports.emg_stale, 0)
        {
            current.emg_stale_ticks += 1;
        }
        current.last_counts = counts;
        current.last_s = now_s + ctx.dt();
        match finished {
            Some(row) => {
                ctx.write(ports.out, &row.to_output());
                self.rows.push(row);
            }
            None => ctx.skip(ports.out),
        }
        Ok(())
    }

    fn stop(&mut self) -> Result<(), ComponentError> {
        if let Some(a) = self.current.take() {
            let (end, counts) = (a.last_s, a.last_counts);
            self.rows.push(a.finish(end, counts));
        }
        let mut text = format_table(self.rows.as_slice());
        if self.reports_staleness {
            table::write_emg_staleness(&mut text, self.rows.as_slice());
        }
        Ok(self.report.finish(&self.rows, &text)?)
    }
}

/// The table as Markdown, one row per phase, then the safety events of each phase that had any and a
/// summary over the whole run.
pub fn format_table(rows: &[PhaseRow]) -> String {
    let mut s = String::from(
        "\nPower assist: per task phase, the hand against the intended path, the wearer's muscle effort \
         (eq. 1 features, fraction of MVC), the control mode and the motors\n\n\
         | phase | t (s) | path RMS (mm) | path max (mm) | EMG mean 16 ch | EMG ch. 12 | EMG mode | F/T mode | motor RMS (N·m) | safety events |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {:.2}–{:.2} | {:.1} | {:.1} | {:.4} | {:.4} | {:.0} % | {:.0} % | {:.2} | {} |",
            r.name(),
            r.start_s,
            r.start_s + r.duration_s,
            1000.0 * r.rms_path_m,
            1000.0 * r.max_path_m,
            r.mean_emg,
            r.mean_ch12,
            100.0 * r.emg_mode_share,
            100.0 * r.ft_mode_share,
            r.rms_motor_nm,
            r.events.total(),
        );
    }
    table::write_events(&mut s, rows);
    table::write_summary(&mut s, rows);
    s
}

#[cfg(test)]
mod tests;

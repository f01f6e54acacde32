//! One phase's scores of [`super`] (`sink.exo_scorer`): what is summed tick by tick, the finished
//! row, and the table's event and summary lines.

use std::fmt::Write as _;

/// The names of the `phase` output's channels, in the order of [`PhaseRow::to_output`].
pub const PHASE_COLUMNS: [&str; 21] = [
    "phase",
    "index",
    "start_s",
    "duration_s",
    "rms_path_m",
    "max_path_m",
    "mean_emg",
    "mean_ch12",
    "emg_mode_share",
    "ft_mode_share",
    "rms_motor_nm",
    "driver_stale_ticks",
    "driver_refused",
    "driver_clamped",
    "estop_presses",
    "torque_limit_hits",
    "velocity_limit_hits",
    "non_finite_refused",
    "monitor_stale_ticks",
    "stopper_ticks",
    "non_finite_samples",
];

/// The names of the eight safety counts, driver's then monitor's (the order of [`Events::counts`]).
pub const EVENT_NAMES: [&str; 8] = [
    "driver stale ticks",
    "driver refused commands",
    "driver clamped commands",
    "e-stop presses",
    "monitor torque-limit hits",
    "monitor velocity-limit hits",
    "monitor non-finite refused",
    "monitor stale ticks",
];

/// ch. 12 of Table 1 (extensor carpi ulnaris), 0-based.
const CH12: usize = 11;

/// The safety events of one phase: the growth of the driver's and the monitor's running counts, and
/// the ticks a robot joint pressed on its stopper.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Events {
    /// In [`EVENT_NAMES`] order.
    pub counts: [f64; 8],
    pub stopper_ticks: u64,
}

impl Events {
    /// Every event of the phase, stopper ticks included.
    pub fn total(&self) -> f64 {
        self.counts.iter().sum::<f64>() + self.stopper_ticks as f64
    }
}

/// What one phase measured. Distances in m, effort in fractions of MVC, torque in N·m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseRow {
    pub phase: u32,
    pub index: u32,
    pub start_s: f64,
    pub duration_s: f64,
    pub rms_path_m: f64,
    pub max_path_m: f64,
    pub mean_emg: f64,
    pub mean_ch12: f64,
    pub emg_mode_share: f64,
    pub ft_mode_share: f64,
    pub rms_motor_nm: f64,
    pub events: Events,
    pub ticks: u64,
    pub non_finite_samples: u64,
    /// Ticks the EMG side was stale (`emg_stale` connected), else 0.
    pub emg_stale_ticks: u64,
}

impl PhaseRow {
    /// "rest", "move to k" or "hold at k".
    pub fn name(&self) -> String {
        match self.phase {
            0 => "rest".into(),
            p if p % 2 == 1 => format!("move to {}", self.index),
            _ => format!("hold at {}", self.index),
        }
    }

    /// The values of the `phase` output, in the order of [`PHASE_COLUMNS`].
    pub fn to_output(&self) -> [f64; PHASE_COLUMNS.len()] {
        let c = self.events.counts;
        [
            self.phase as f64,
            self.index as f64,
            self.start_s,
            self.duration_s,
            self.rms_path_m,
            self.max_path_m,
            self.mean_emg,
            self.mean_ch12,
            self.emg_mode_share,
            self.ft_mode_share,
            self.rms_motor_nm,
            c[0],
            c[1],
            c[2],
            c[3],
            c[4],
            c[5],
            c[6],
            c[7],
            self.events.stopper_ticks as f64,
            self.non_finite_samples as f64,
        ]
    }
}

/// The sums of the phase under way.
#[derive(Clone, Copy, Debug)]
pub struct Accumulator {
    /// The phase label as read (compared exactly: the wearer writes whole numbers).
    pub phase: f64,
    index: f64,
    start_s: f64,
    counts_at_start: [f64; 8],
    /// The counts at the phase's last tick, and the end of that tick, s.
    pub last_counts: [f64; 8],
    pub last_s: f64,
    ticks: u64,
    scored: u64,
    sum_sq_path: f64,
    max_path: f64,
    sum_emg: f64,
    sum_ch12: f64,
    emg_ticks: u64,
    ft_ticks: u64,
    sum_sq_motor: f64,
    stopper_ticks: u64,
    non_finite: u64,
    /// Ticks the EMG side was stale.
    pub emg_stale_ticks: u64,
}

impl Accumulator {
    pub fn new(phase: f64, index: f64, start_s: f64, counts: [f64; 8]) -> Accumulator {
        Accumulator {
            phase,
            index,
            start_s,
            counts_at_start: counts,
            last_counts: counts,
            last_s: start_s,
            ticks: 0,
            scored: 0,
            sum_sq_path: 0.0,
            max_path: 0.0,
            sum_emg: 0.0,
            sum_ch12: 0.0,
            emg_ticks: 0,
            ft_ticks: 0,
            sum_sq_motor: 0.0,
            stopper_ticks: 0,
            non_finite: 0,
            emg_stale_ticks: 0,
        }
    }

    /// Adds one tick: the hand's distance from the intended hand (m), the 16 features, the EMG share
    /// α, the motor torques and whether a joint was on its stopper.
    pub fn add(&mut self, path_m: f64, features: &[f64], alpha: f64, motor: &[f64], stopper: bool) {
        self.ticks += 1;
        let mean = features.iter().sum::<f64>() / features.len() as f64;
        let motor_sq = motor.iter().map(|t| t * t).sum::<f64>();
        if !(path_m.is_finite() && mean.is_finite() && motor_sq.is_finite() && alpha.is_finite()) {
            self.non_finite += 1;
        } else {
            self.scored += 1;
            self.sum_sq_path += path_m * path_m;
            self.max_path = self.max_path.max(path_m);
            self.sum_emg += mean;
            self.sum_ch12 += features[CH12];
            self.sum_sq_motor += motor_sq;
        }
        if alpha >= 1.0 {
            self.emg_ticks += 1;
        } else if alpha <= 0.0 {
            self.ft_ticks += 1;
        }
        if stopper {
            self.stopper_ticks += 1;
        }
    }

    /// The phase's row, ended at `end_s` with the running counts `counts`.
    pub fn finish(self, end_s: f64, counts: [f64; 8]) -> PhaseRow {
        let n = self.scored.max(1) as f64;
        let ticks = self.ticks.max(1) as f64;
        let mut events = Events {
            counts: [0.0; 8],
            stopper_ticks: self.stopper_ticks,
        };
        for (e, (now, then)) in events
            .counts
            .iter_mut()
            .zip(counts.iter().zip(&self.counts_at_start))
        {
            *e = now - then;
        }
        PhaseRow {
            phase: self.phase as u32,
            index: self.index as u32,
            start_s: self.start_s,
            duration_s: end_s - self.start_s,
            rms_path_m: (self.sum_sq_path / n).sqrt(),
            max_path_m: self.max_path,
            mean_emg: self.sum_emg / n,
            mean_ch12: self.sum_ch12 / n,
            emg_mode_share: self.emg_ticks as f64 / ticks,
            ft_mode_share: self.ft_ticks as f64 / ticks,
            rms_motor_nm: (self.sum_sq_motor / n).sqrt(),
            events,
            ticks: self.ticks,
            non_finite_samples: self.non_finite,
            emg_stale_ticks: self.emg_stale_ticks,
        }
    }
}

/// The distance between the hand points (x, y, z, the first three channels) of two hand frames, m.
pub fn hand_distance(hand: &[f64], intended: &[f64]) -> f64 {
    (0..3)
        .map(|i| (hand[i] - intended[i]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// A line per phase with safety events, naming each; "no safety event" when there were none.
pub fn write_events(s: &mut String, rows: &[PhaseRow]) {
    let mut any = false;
    for r in rows.iter().filter(|r| r.events.total() > 0.0) {
        if !any {
            s.push_str("\nSafety events:\n");
            any = true;
        }
        let mut parts: Vec<String> = EVENT_NAMES
            .iter()
            .zip(&r.events.counts)
            .filter(|(_, c)| **c > 0.0)
            .map(|(name, c)| format!("{c} {name}"))
            .collect();
        if r.events.stopper_ticks > 0 {
            parts.push(format!("{} ticks on a stopper", r.events.stopper_ticks));
        }
        let _ = writeln!(s, "- {}: {}", r.name(), parts.join(", "));
    }
    if !any {
        s.push_str("\nNo safety event in any phase.\n");
    }
    let bad: u64 = rows.iter().map(|r| r.non_finite_samples).sum();
    if bad > 0 {
        let _ = writeln!(
            s,
            "{bad} ticks had a non-finite hand, feature or torque and were not scored."
        );
    }
}

/// The whole run: the tick-weighted means over the moving and holding phases (rest excluded).
pub fn write_summary(s: &mut String, rows: &[PhaseRow]) {
    let task: Vec<&PhaseRow> = rows.iter().filter(|r| r.phase > 0).collect();
    let ticks: f64 = task.iter().map(|r| r.ticks as f64).sum::<f64>().max(1.0);
    let mean =
        |f: fn(&PhaseRow) -> f64| task.iter().map(|r| f(r) * r.ticks as f64).sum::<f64>() / ticks;
    let rms_path = mean(|r| r.rms_path_m * r.rms_path_m).sqrt();
    let max_path = task.iter().map(|r| r.max_path_m).fold(0.0, f64::max);
    let _ = writeln!(
        s,
        "\nOver the task ({} phases after the rest): path RMS {:.1} mm, max {:.1} mm; EMG mean {:.4} (ch. 12 {:.4}) of MVC; {:.0} % of the time in EMG mode, {:.0} % in F/T mode; motor RMS {:.2} N·m; {} safety events.",
        task.len(),
        1000.0 * rms_path,
        1000.0 * max_path,
        mean(|r| r.mean_emg),
        mean(|r| r.mean_ch12),
        100.0 * mean(|r| r.emg_mode_share),
        100.0 * mean(|r| r.ft_mode_share),
        mean(|r| r.rms_motor_nm * r.rms_motor_nm).sqrt(),
        rows.iter().map(|r| r.events.total()).sum::<f64>(),
    );
}

/// Where the EMG side was stale (the acquisition host stopped or lost): ticks per phase, and what the
/// robot side did meanwhile.
pub fn write_emg_staleness(s: &mut String, rows: &[PhaseRow]) {
    let total: u64 = rows.iter().map(|r| r.emg_stale_ticks).sum();
    if total == 0 {
        s.push_str("\nEMG side (features, eq. 2 torques): never stale.\n");
        return;
    }
    let parts: Vec<String> = rows
        .iter()
        .filter(|r| r.emg_stale_ticks > 0)
        .map(|r| format!("{} {}", r.name(), r.emg_stale_ticks))
        .collect();
    let _ = writeln!(
        s,
        "\nEMG side (features, eq. 2 torques) stale on {total} tick{} ({}): the mode switch ran the \
         controller on the F/T sensors (force mode) for them, the safety monitor's limits and the \
         driver's stoppers and e-stops acting as ever.",
        if total == 1 { "" } else { "s" },
        parts.join(", ")
    );
}

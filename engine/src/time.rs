//! Time on one graph timeline: integer nanoseconds since the graph's start, rates as exact rationals.
//!
//! Tick `k` of a component with rate `num/den` Hz happens at `floor(k · 1e9 · den / num)` ns, computed
//! afresh for every `k` in 128-bit integers, so a 30 Hz component stays on its grid for any run length
//! (there is no accumulated period and hence no floating drift).

use std::fmt;
use std::str::FromStr;

use thiserror::Error;

/// A point on the graph timeline, in nanoseconds since the graph started.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Time(pub u64);

impl Time {
    pub const ZERO: Time = Time(0);

    /// `s` seconds rounded to whole nanoseconds; negative and NaN give zero, too large the last instant.
    pub fn from_secs_f64(s: f64) -> Time {
        Time((s * 1e9).round() as u64)
    }
    pub fn as_nanos(self) -> u64 {
        self.0
    }
    pub fn as_secs_f64(self) -> f64 {
        self.0 as f64 * 1e-9
    }
    /// `self - earlier`, or zero when `earlier` is later.
    pub fn saturating_since(self, earlier: Time) -> Span {
        Span(self.0.saturating_sub(earlier.0))
    }
    pub fn saturating_sub(self, span: Span) -> Time {
        Time(self.0.saturating_sub(span.0))
    }
}

/// Saturating: a time past the end of the timeline is its last instant.
impl std::ops::Add<Span> for Time {
    type Output = Time;
    fn add(self, rhs: Span) -> Time {
        Time(self.0.saturating_add(rhs.0))
    }
}

impl fmt::Display for Time {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:.6} s", self.as_secs_f64())
    }
}

/// A length of time in nanoseconds (a duration, a period, a maximum age).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Span(pub u64);

impl Span {
    /// `ms` milliseconds (saturating at the longest span, about 584 years).
    pub const fn from_millis(ms: u64) -> Span {
        Span(ms.saturating_mul(1_000_000))
    }
    /// `s` seconds (saturating at the longest span).
    pub const fn from_secs(s: u64) -> Span {
        Span(s.saturating_mul(1_000_000_000))
    }
    /// `s` seconds rounded to whole nanoseconds; negative and NaN give zero, too large the longest span.
    pub fn from_secs_f64(s: f64) -> Span {
        Span((s * 1e9).round() as u64)
    }
    pub fn as_nanos(self) -> u64 {
        self.0
    }
    pub fn as_secs_f64(self) -> f64 {
        self.0 as f64 * 1e-9
    }
    pub fn as_std(self) -> std::time::Duration {
        std::time::Duration::from_nanos(self.0)
    }
}

impl fmt::Display for Span {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let ns = self.0;
        if ns.is_multiple_of(1_000_000_000) {
            write!(f, "{} s", ns / 1_000_000_000)
        } else if ns.is_multiple_of(1_000_000) {
            write!(f, "{} ms", ns / 1_000_000)
        } else if ns.is_multiple_of(1_000) {
            write!(f, "{} us", ns / 1_000)
        } else {
            write!(f, "{ns} ns")
        }
    }
}

/// A tick rate in hertz, held exactly as the reduced fraction `num / den`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Rate {
    num: u64,
    den: u64,
}

impl Rate {
    /// The fastest rate the engine schedules: periods under 1 µs are beyond what it does meaningfully.
    pub const MAX_HZ: u64 = 1_000_000;

    /// `num / den` Hz. Both must be positive and the rate at most [`Rate::MAX_HZ`].
    pub const fn new(num: u64, den: u64) -> Result<Rate, TimeParseError> {
        if num == 0 || den == 0 {
            return Err(TimeParseError::ZeroRate);
        }
        let g = gcd(num, den);
        let (num, den) = (num / g, den / g);
        if (num as u128) > Rate::MAX_HZ as u128 * den as u128 {
            return Err(TimeParseError::RateTooHigh);
        }
        Ok(Rate { num, den })
    }
    /// `hz` hertz: an error for zero and above [`Rate::MAX_HZ`].
    pub const fn hz(hz: u64) -> Result<Rate, TimeParseError> {
        Rate::new(hz, 1)
    }
    pub fn as_hz_f64(self) -> f64 {
        self.num as f64 / self.den as f64
    }
    /// The rate as its reduced fraction `(num, den)` of hertz.
    pub fn fraction(self) -> (u64, u64) {
        (self.num, self.den)
    }
    /// The time of tick `k`: `floor(k · 1e9 · den / num)` ns.
    pub fn tick_time(self, k: u64) -> Time {
        Time(((k as u128 * 1_000_000_000u128 * self.den as u128) / self.num as u128) as u64)
    }
    /// The number of ticks with time strictly before `t`.
    pub fn ticks_before(self, t: Time) -> u64 {
        // smallest k with tick_time(k) >= t, i.e. ceil(t·num / (1e9·den)).
        let n = t.0 as u128 * self.num as u128;
        let d = 1_000_000_000u128 * self.den as u128;
        n.div_ceil(d) as u64
    }
    /// The nominal period, rounded down to whole nanoseconds.
    pub fn period(self) -> Span {
        Span(((1_000_000_000u128 * self.den as u128) / self.num as u128) as u64)
    }
    /// `self / other` as a float (how many of my ticks per one of theirs).
    pub fn ratio_to(self, other: Rate) -> f64 {
        self.as_hz_f64() / other.as_hz_f64()
    }
    /// The largest number of `self` ticks that can fall in one half-open period of `slower`.
    pub fn max_ticks_per_period_of(self, slower: Rate) -> usize {
        // ceil(self/slower) bounds it; +1 covers the floor rounding of tick times.
        let n = self.num as u128 * slower.den as u128;
        let d = self.den as u128 * slower.num as u128;
        n.div_ceil(d) as usize + 1
    }
}

impl fmt::Display for Rate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.den == 1 {
            if self.num.is_multiple_of(1000) {
                write!(f, "{} kHz", self.num / 1000)
            } else {
                write!(f, "{} Hz", self.num)
            }
        } else {
            write!(f, "{} Hz", self.as_hz_f64())
        }
    }
}

/// Walks the ticks of one rate in order without dividing: tick `k`'s time is `floor(k · P / num)` with
/// `P = 1e9 · den`, kept as quotient and remainder and advanced by `P / num` and `P % num` each tick, so
/// it equals [`Rate::tick_time`] exactly for every `k`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TickClock {
    tick: u64,
    time_ns: u64,
    rem: u64,
    step_q: u64,
    step_r: u64,
    rate: Rate,
}

impl TickClock {
    pub fn new(rate: Rate) -> TickClock {
        let p = 1_000_000_000u128 * rate.den as u128;
        TickClock {
            tick: 0,
            time_ns: 0,
            rem: 0,
            step_q: (p / rate.num as u128) as u64,
            step_r: (p % rate.num as u128) as u64,
            rate,
        }
    }
    /// A clock whose current tick is `k` (for a component that joins a running timeline).
    pub fn at_tick(rate: Rate, k: u64) -> TickClock {
        let mut c = TickClock::new(rate);
        let kp = k as u128 * 1_000_000_000u128 * rate.den as u128;
        c.tick = k;
        c.time_ns = (kp / rate.num as u128) as u64;
        c.rem = (kp % rate.num as u128) as u64;
        c
    }
    /// The rate it ticks at.
    pub fn rate(&self) -> Rate {
        self.rate
    }
    /// The index of the current tick.
    pub fn tick(&self) -> u64 {
        self.tick
    }
    /// The time of the current tick.
    pub fn time(&self) -> Time {
        Time(self.time_ns)
    }
    /// The time of the tick before the current one; `None` at tick 0. Exact: [`TickClock::advance`]
    /// carried a nanosecond into the time exactly when it left the remainder below `step_r`.
    pub fn previous(&self) -> Option<Time> {
        let carried = u64::from(self.rem < self.step_r);
        (self.tick > 0).then(|| Time(self.time_ns - self.step_q - carried))
    }
    /// Moves to the next tick.
    pub fn advance(&mut self) {
        self.tick += 1;
        self.time_ns += self.step_q;
        self.rem += self.step_r;
        if self.rem >= self.rate.num {
            self.rem -= self.rate.num;
            self.time_ns += 1;
        }
    }
}

const fn gcd(mut a: u64, mut b: u64) -> u64 {
    while b != 0 {
        let r = a % b;
        a = b;
        b = r;
    }
    a
}

#[derive(Debug, Error, PartialEq, Eq)]
pub enum TimeParseError {
    #[error("`{0}` is not a number followed by a unit")]
    Malformed(String),
    #[error("unknown unit `{unit}` (use {expected})")]
    UnknownUnit {
        unit: String,
        expected: &'static str,
    },
    #[error("a rate must be above zero")]
    ZeroRate,
    #[error("rates above 1 MHz are not supported")]
    RateTooHigh,
    #[error("`{0}` has more precision than whole nanoseconds")]
    TooPrecise(String),
}

/// Splits "12.5 ms" into the exact decimal mantissa `125`, exponent `-1` and unit `ms`.
fn split_decimal(text: &str) -> Result<(u128, u32, &str), TimeParseError> {
    let s = text.trim();
    let end = s
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(s.len());
    let (number, unit) = (&s[..end], s[end..].trim());
    let malformed = || TimeParseError::Malformed(text.to_string());
    if number.is_empty() || number.matches('.').count() > 1 || number == "." {
        return Err(malformed());
    }
    let (int, frac) = number.split_once('.').unwrap_or((number, ""));
    if frac.len() > 18 {
        return Err(malformed());
    }
    let digits = format!("{int}{frac}");
    let mantissa: u128 = digits.parse().map_err(|_| malformed())?;
    Ok((mantissa, frac.len() as u32, unit))
}

impl FromStr for Rate {
    type Err = TimeParseError;
    /// Parses "30 Hz", "1 kHz", "2.5Hz", "0.5 MHz".
    fn from_str(text: &str) -> Result<Rate, TimeParseError> {
        let (mantissa, scale, unit) = split_decimal(text)?;
        let mult: u128 = match unit {
            "Hz" | "hz" => 1,
            "kHz" | "khz" => 1_000,
            "MHz" | "mhz" => 1_000_000,
            _ => {
                return Err(TimeParseError::UnknownUnit {
                    unit: unit.to_string(),
                    expected: "Hz, kHz or MHz, e.g. \"30 Hz\"",
                })
            }
        };
        let num = mantissa * mult;
        let den = 10u128.pow(scale);
        let g = gcd128(num, den);
        let (num, den) = (num / g, den / g);
        if num > u64::MAX as u128 || den > u64::MAX as u128 {
            return Err(TimeParseError::Malformed(text.to_string()));
        }
        Rate::new(num as u64, den as u64)
    }
}

fn gcd128(mut a: u128, mut b: u128) -> u128 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a.max(1)
}

impl FromStr for Span {
    type Err = TimeParseError;
    /// Parses "10 s", "100 ms", "250 us", "1.5 s", "2 min", "40 ns".
    fn from_str(text: &str) -> Result<Span, TimeParseError> {
        let (mantissa, scale, unit) = split_decimal(text)?;
        let ns_per_unit: u128 = match unit {
            "ns" => 1,
            "us" | "µs" => 1_000,
            "ms" => 1_000_000,
            "s" => 1_000_000_000,
            "min" => 60_000_000_000,
            "h" => 3_600_000_000_000,
            _ => {
                return Err(TimeParseError::UnknownUnit {
                    unit: unit.to_string(),
                    expected: "ns, us, ms, s, min or h, e.g. \"100 ms\"",
                })
            }
        };
        let total = mantissa * ns_per_unit;
        let div = 10u128.pow(scale);
        if !total.is_multiple_of(div) {
            return Err(TimeParseError::TooPrecise(text.to_string()));
        }
        let ns = total / div;
        u64::try_from(ns)
            .map(Span)
            .map_err(|_| TimeParseError::Malformed(text.to_string()))
    }
}

/// How a run advances through the graph timeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClockMode {
    /// As fast as possible and deterministic: same graph and seed, bit-identical outputs.
    Sim,
    /// Real time: each instant starts when the monotonic clock reaches it.
    Wall,
}

impl FromStr for ClockMode {
    type Err = String;
    fn from_str(s: &str) -> Result<ClockMode, String> {
        match s {
            "sim" => Ok(ClockMode::Sim),
            "wall" => Ok(ClockMode::Wall),
            _ => Err(format!("unknown clock `{s}`; use `sim` or `wall`")),
        }
    }
}

impl fmt::Display for ClockMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ClockMode::Sim => "sim",
            ClockMode::Wall => "wall",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_parse_exactly() {
        assert_eq!("30 Hz".parse::<Rate>().unwrap(), Rate::new(30, 1).unwrap());
        assert_eq!("1 kHz".parse::<Rate>().unwrap(), Rate::hz(1000).unwrap());
        assert_eq!("2.5Hz".parse::<Rate>().unwrap(), Rate::new(5, 2).unwrap());
        assert!(matches!(
            "30 Hertz".parse::<Rate>(),
            Err(TimeParseError::UnknownUnit { .. })
        ));
        assert_eq!("0 Hz".parse::<Rate>(), Err(TimeParseError::ZeroRate));
        assert!("fast".parse::<Rate>().is_err());
    }

    #[test]
    fn integer_rates_out_of_range_are_errors_not_panics() {
        assert_eq!(Rate::hz(0), Err(TimeParseError::ZeroRate));
        assert_eq!(Rate::hz(2_000_000), Err(TimeParseError::RateTooHigh));
        assert_eq!(Rate::hz(1_000_000).unwrap().period(), Span(1_000));
        assert_eq!(Span::from_secs(u64::MAX), Span(u64::MAX));
        assert_eq!(Time(u64::MAX - 1) + Span(5), Time(u64::MAX));
    }

    #[test]
    fn spans_parse_exactly() {
        assert_eq!("10 s".parse::<Span>().unwrap(), Span::from_secs(10));
        assert_eq!("100 ms".parse::<Span>().unwrap(), Span::from_millis(100));
        assert_eq!("1.5 s".parse::<Span>().unwrap(), Span(1_500_000_000));
        assert_eq!("250us".parse::<Span>().unwrap(), Span(250_000));
        assert_eq!(
            "0.5 ns".parse::<Span>(),
            Err(TimeParseError::TooPrecise("0.5 ns".into()))
        );
        assert!("ten seconds".parse::<Span>().is_err());
    }

    #[test]
    fn thirty_hz_stays_on_its_grid_for_an_hour() {
        let r = Rate::hz(30).unwrap();
        let one_hour_ticks = 30 * 3600;
        assert_eq!(r.tick_time(one_hour_ticks), Time(3600 * 1_000_000_000));
        assert_eq!(r.tick_time(1), Time(33_333_333));
        assert_eq!(r.tick_time(3), Time(100_000_000));
        assert_eq!(r.ticks_before(Time(3600 * 1_000_000_000)), one_hour_ticks);
        assert_eq!(r.ticks_before(Time(33_333_334)), 2);
    }

    #[test]
    fn the_tick_clock_walks_the_same_grid_as_tick_time() {
        for rate in [
            Rate::hz(30).unwrap(),
            Rate::hz(1000).unwrap(),
            Rate::hz(400).unwrap(),
            Rate::new(5, 2).unwrap(),
            Rate::hz(7).unwrap(),
        ] {
            let mut c = TickClock::new(rate);
            for k in 0..100_000 {
                assert_eq!(c.time(), rate.tick_time(k), "{rate} tick {k}");
                assert_eq!(c.tick(), k);
                assert_eq!(c.previous(), k.checked_sub(1).map(|p| rate.tick_time(p)));
                if k % 9973 == 0 {
                    let j = TickClock::at_tick(rate, k);
                    assert_eq!((j.time(), j.rem), (c.time(), c.rem));
                    assert_eq!(j.previous(), c.previous());
                }
                c.advance();
            }
        }
    }

    #[test]
    fn fast_ticks_per_slow_period_is_an_upper_bound() {
        assert_eq!(
            Rate::hz(1000)
                .unwrap()
                .max_ticks_per_period_of(Rate::hz(400).unwrap()),
            4
        );
        assert_eq!(
            Rate::hz(1000)
                .unwrap()
                .max_ticks_per_period_of(Rate::hz(1000).unwrap()),
            2
        );
    }
}

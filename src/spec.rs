//! Numeric options written down once: name, description, default and accepted range. The
//! cores validate with them, the CLI parses its flags with them, and the ROS nodes declare,
//! check and describe their parameters with them.
use std::fmt;

/// The values a numeric option accepts (always finite).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Range {
    /// lo < x < hi.
    Between(f64, f64),
    /// lo ≤ x ≤ hi.
    Within(f64, f64),
    /// x > lo.
    Above(f64),
    /// x ≥ lo.
    AtLeast(f64),
}

impl Range {
    pub fn contains(self, x: f64) -> bool {
        x.is_finite()
            && match self {
                Range::Between(lo, hi) => lo < x && x < hi,
                Range::Within(lo, hi) => lo <= x && x <= hi,
                Range::Above(lo) => x > lo,
                Range::AtLeast(lo) => x >= lo,
            }
    }

    /// The smallest closed interval holding the range (what ROS 2's `FloatingPointRange`,
    /// whose ends are inclusive, can say).
    pub fn closure(self) -> (f64, f64) {
        match self {
            Range::Between(lo, hi) | Range::Within(lo, hi) => (lo, hi),
            Range::Above(lo) | Range::AtLeast(lo) => (lo, f64::MAX),
        }
    }

    /// Whether an end of the closure is itself refused.
    pub fn is_open(self) -> bool {
        matches!(self, Range::Between(..) | Range::Above(_))
    }
}

/// A numeric option of a lander, a learner or a node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FloatSpec {
    pub name: &'static str,
    pub description: &'static str,
    pub default: f64,
    pub range: Range,
}

/// A value outside its option's range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{requirement}, got {value}")]
pub struct OutOfRange {
    /// What the option needs, e.g. "gravity must satisfy -12 < gravity < 0".
    pub requirement: String,
    pub value: f64,
}

impl FloatSpec {
    /// What the option needs, in words.
    pub fn requirement(&self) -> String {
        let n = self.name;
        match self.range {
            Range::Between(lo, hi) => format!("{n} must satisfy {lo} < {n} < {hi}"),
            Range::Within(lo, hi) => format!("{n} must be in [{lo}, {hi}]"),
            Range::Above(lo) => format!("{n} must be a finite number > {lo}"),
            Range::AtLeast(lo) => format!("{n} must be a finite number >= {lo}"),
        }
    }

    pub fn check(&self, value: f64) -> Result<f64, OutOfRange> {
        if self.range.contains(value) {
            Ok(value)
        } else {
            Err(OutOfRange {
                requirement: self.requirement(),
                value,
            })
        }
    }

    /// Parses and checks a command-line value (a clap value parser).
    pub fn parse(&self, s: &str) -> Result<f64, String> {
        let value: f64 = s.trim().parse().map_err(|e| format!("{s:?}: {e}"))?;
        self.check(value).map_err(|e| e.to_string())
    }
}

impl fmt::Display for FloatSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}; {}", self.description, self.requirement())
    }
}

/// An option that takes one of a few names (a physics profile, a mode, a schedule).
pub trait Choice: Copy + Sized + 'static {
    const ALL: &'static [Self];
    /// The name in parameters, checkpoints and JSON.
    fn name(self) -> &'static str;
    /// The spelling on the command line (the name, unless a flag reads better otherwise).
    fn flag_name(self) -> &'static str {
        self.name()
    }
    /// Either spelling.
    fn from_name(s: &str) -> Option<Self> {
        Self::ALL
            .iter()
            .copied()
            .find(|c| c.name() == s || c.flag_name() == s)
    }
}

/// Every name of a [`Choice`].
pub fn names<T: Choice>() -> Vec<&'static str> {
    T::ALL.iter().map(|c| c.name()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: FloatSpec = FloatSpec {
        name: "gravity",
        description: "m/s²",
        default: -10.0,
        range: Range::Between(-12.0, 0.0),
    };

    #[test]
    fn open_ends_and_non_finite_values_are_refused() {
        for x in [-12.0, 0.0, f64::NAN, f64::NEG_INFINITY] {
            assert!(G.check(x).is_err(), "{x}");
        }
        assert_eq!(G.check(-11.99), Ok(-11.99));
        assert!(Range::AtLeast(0.0).contains(0.0));
        assert!(!Range::Above(0.0).contains(0.0));
        assert!(!Range::AtLeast(0.0).contains(f64::INFINITY));
    }

    #[test]
    fn parse_errors_say_what_the_option_needs() {
        assert_eq!(G.parse("-5"), Ok(-5.0));
        assert_eq!(
            G.parse("3").unwrap_err(),
            "gravity must satisfy -12 < gravity < 0, got 3"
        );
        assert!(G.parse("fast").unwrap_err().contains("\"fast\""));
    }
}

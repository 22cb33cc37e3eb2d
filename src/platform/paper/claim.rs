//! The paper's claims and the one rule that gives each its verdict from the measured numbers
//! (never written by hand): [`verdict`].

use serde::Serialize;

/// How far above a claimed cost is still "partly" ([`Rule::AtMost`]).
pub const FACTOR: f64 = 2.0;
/// The share of a claimed factor a measurement must reach to reproduce it ([`Rule::AtLeast`]:
/// "nearly 5 times" is reproduced from 4, not by 3).
pub const AT_LEAST_SHARE: f64 = 0.8;
/// The least measured ratio that reproduces a claim of a side only ([`Rule::Side`]).
pub const SIDE_MARGIN: f64 = 1.1;
/// How far above a claimed cost reproduces it ([`Rule::AtMost`]).
pub const AT_MOST_SLACK: f64 = 1.25;

/// What a claim says of its measured ratio.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Rule {
    /// An improvement of `paper` times: the ratio (old over new) is above 1 on the claimed
    /// side; reproduced if it is also at least `paper x AT_LEAST_SHARE`, partly if it is short
    /// by more.
    AtLeast,
    /// A cost of about `paper` at most: reproduced up to `paper x AT_MOST_SLACK`, partly up to
    /// `paper x FACTOR`.
    AtMost,
    /// A side only (no size claimed): reproduced from `SIDE_MARGIN`, partly above 1.
    Side,
}

impl Rule {
    /// The rule in words, as the report states it.
    pub fn text(self) -> String {
        match self {
            Rule::AtLeast => format!(
                "at least: reproduced if ours > 1 and ours >= paper x {AT_LEAST_SHARE}; partly if ours > 1; else not"
            ),
            Rule::AtMost => format!(
                "at most: reproduced if ours <= paper x {AT_MOST_SLACK}; partly if ours <= paper x {FACTOR}; else not"
            ),
            Rule::Side => {
                format!("side: reproduced if ours >= {SIDE_MARGIN}; partly if ours > 1; else not")
            }
        }
    }
}

/// A claim's verdict.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// On the claimed side and of about the claimed size.
    Reproduced,
    /// On the claimed side, short of the claimed size.
    Partly,
    /// Not on the claimed side.
    Not,
}

impl Verdict {
    /// Its name in the report.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Reproduced => "reproduced",
            Verdict::Partly => "partly",
            Verdict::Not => "not",
        }
    }
}

/// The verdict of `rule` on a claimed `paper` figure and our `measured` one. A measurement
/// that is not a finite number reproduces nothing.
pub fn verdict(rule: Rule, paper: f64, measured: f64) -> Verdict {
    if !measured.is_finite() {
        return Verdict::Not;
    }
    let (full, part) = match rule {
        Rule::AtLeast => (
            measured > 1.0 && measured >= paper * AT_LEAST_SHARE,
            measured > 1.0,
        ),
        Rule::AtMost => (
            measured <= paper * AT_MOST_SLACK,
            measured <= paper * FACTOR,
        ),
        Rule::Side => (measured >= SIDE_MARGIN, measured > 1.0),
    };
    match (full, part) {
        (true, _) => Verdict::Reproduced,
        (false, true) => Verdict::Partly,
        _ => Verdict::Not,
    }
}

/// One claim of the paper against our measurement.
#[derive(Clone, Debug, Serialize)]
pub struct Claim {
    /// The section it belongs to (e.g. `fig1`).
    pub section: String,
    /// The claim, in our words.
    pub text: String,
    /// How it is judged.
    pub rule: Rule,
    /// The paper's figure (a ratio; 1 where it claims a side only).
    pub paper: f64,
    /// Ours, the same ratio measured on our scenes.
    pub measured: f64,
    /// `measured / paper`.
    pub ratio: f64,
    /// [`verdict`] of the three above.
    pub verdict: Verdict,
    /// One sentence on the agreement or the reason for a difference.
    pub why: String,
}

impl Claim {
    /// A claim judged by `rule`.
    pub fn new(section: &str, text: &str, rule: Rule, paper: f64, measured: f64) -> Self {
        Self {
            section: section.to_string(),
            text: text.to_string(),
            rule,
            paper,
            measured,
            ratio: measured / paper,
            verdict: verdict(rule, paper, measured),
            why: String::new(),
        }
    }

    /// With its sentence: `agree` where it is reproduced, `differ` otherwise.
    pub fn why(mut self, agree: &str, differ: &str) -> Self {
        self.why = if self.verdict == Verdict::Reproduced {
            agree
        } else {
            differ
        }
        .to_string();
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rule_at_its_edges() {
        assert_eq!(verdict(Rule::AtLeast, 5.0, 4.0), Verdict::Reproduced);
        assert_eq!(verdict(Rule::AtLeast, 5.0, 3.9), Verdict::Partly);
        assert_eq!(verdict(Rule::AtLeast, 1.5, 0.9), Verdict::Not);
        assert_eq!(verdict(Rule::AtMost, 2.0, 2.5), Verdict::Reproduced);
        assert_eq!(verdict(Rule::AtMost, 2.0, 3.9), Verdict::Partly);
        assert_eq!(verdict(Rule::AtMost, 2.0, 4.1), Verdict::Not);
        assert_eq!(verdict(Rule::Side, 1.0, 1.05), Verdict::Partly);
        assert_eq!(verdict(Rule::Side, 1.0, f64::NAN), Verdict::Not);
    }
}

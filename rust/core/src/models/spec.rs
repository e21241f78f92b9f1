//! The description of one model parameter, shared by every model: public name, paper symbol,
//! unit, default, allowed range, the effect it belongs to and its source. Models keep one table
//! of these; validation, listings and the bindings read it.

use crate::error::{short, SolveError};

/// One parameter: name (public: Python, JSON), paper symbol, unit, default, allowed range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamSpec {
    pub name: &'static str,
    pub symbol: &'static str,
    pub unit: &'static str,
    pub default: f64,
    /// Lower bound; excluded when `lo_open`.
    pub lo: f64,
    pub lo_open: bool,
    /// Upper bound (included; `f64::INFINITY` for none).
    pub hi: f64,
    /// The effect (catalogue name, docs/effects.md) this parameter belongs to; `None` for the base model.
    pub effect: Option<&'static str>,
    /// Where the value comes from and what it means.
    pub doc: &'static str,
}

impl ParamSpec {
    /// The allowed range as text, e.g. "(0, inf)", "[1, 10]" or "(0, 1e+12]".
    pub fn range_text(&self) -> String {
        let fmt = |v: f64| if v.is_infinite() { "inf".to_string() } else { short(v) };
        let open_hi = self.hi.is_infinite();
        format!(
            "{}{}, {}{}",
            if self.lo_open { "(" } else { "[" },
            fmt(self.lo),
            fmt(self.hi),
            if open_hi { ")" } else { "]" }
        )
    }

    /// Is `v` allowed?
    pub fn allows(&self, v: f64) -> bool {
        v.is_finite() && (if self.lo_open { v > self.lo } else { v >= self.lo }) && v <= self.hi
    }

    /// Check `v`; the message names the parameter, the value, the allowed range and (where they
    /// add something) the paper symbol and the unit.
    pub fn check(&self, v: f64) -> Result<f64, SolveError> {
        if self.allows(v) {
            return Ok(v);
        }
        let mut what = Vec::new();
        if self.symbol != self.name {
            what.push(self.symbol.to_string());
        }
        if !matches!(self.unit, "1" | "-" | "") {
            what.push(format!("unit {}", self.unit));
        }
        let what = if what.is_empty() { String::new() } else { format!(" ({})", what.join(", ")) };
        Err(SolveError::InvalidInput(format!(
            "{} = {} is outside the allowed range {}{}",
            self.name,
            short(v),
            self.range_text(),
            what
        )))
    }
}


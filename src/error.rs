//! The library's error type.
//!
//! Errors are built only while loading and validating inputs, never inside a
//! per-step loop: a step that cannot be served is a counted condition (trace
//! miss), not an error.

use std::path::PathBuf;

/// Result alias for the library.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong while loading inputs or building a vehicle.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read or written.
    #[error("{}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },
    /// An error inside a named input file (a cycle CSV or vehicle TOML).
    #[error("{file}")]
    InFile {
        /// The file, as the user named it.
        file: String,
        /// What is wrong in it.
        #[source]
        source: Box<Error>,
    },
    /// A malformed line of a cycle file (1-based line number).
    #[error("line {line}: {message}")]
    Line {
        /// 1-based line number in the file.
        line: u64,
        /// What is wrong.
        message: String,
    },
    /// A TOML syntax or type error (1-based line and column).
    #[error("line {line}, column {column}: {message}")]
    Toml {
        /// 1-based line number.
        line: usize,
        /// 1-based column number.
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// A value that is out of its valid range or inconsistent with others.
    #[error("{field}: {message}")]
    Invalid {
        /// Dotted path of the offending field (`glider.mass_kg`).
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// A drive cycle that is not valid as a whole (too short, not increasing).
    #[error("cycle `{name}`: {message}")]
    Cycle {
        /// Cycle name.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// A long run (a sweep) was stopped before it finished.
    #[error("interrupted before the end")]
    Interrupted,
    /// A cycle name that is neither a standard cycle nor a readable file.
    #[error("unknown cycle `{0}` ({hint})", hint = crate::cycle::unknown_cycle_hint(.0))]
    UnknownCycle(String),
}

impl Error {
    /// An [`Error::Invalid`] for `field`; control characters in either
    /// (echoed from the input) are [`escaped`].
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Invalid {
            field: escaped(field.into()),
            message: escaped(message.into()),
        }
    }

    /// Wraps this error as occurring in `file` (its name [`escaped`]).
    pub fn in_file(self, file: impl Into<String>) -> Self {
        Error::InFile {
            file: escaped(file.into()),
            source: Box::new(self),
        }
    }
}

/// `text` with its control characters (newlines, terminal escape
/// sequences) and bidirectional-text overrides escaped as `\n`, `\u{1b}`,
/// so that input echoed in a message keeps it on one line and inert.
pub fn escaped(text: String) -> String {
    let unsafe_char =
        |c: char| c.is_control() || matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}');
    if !text.chars().any(unsafe_char) {
        return text;
    }
    let mut safe = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        if unsafe_char(c) {
            safe.extend(c.escape_default());
        } else {
            safe.push(c);
        }
    }
    safe
}

/// `x` in a short form for messages: plain decimals for everyday
/// magnitudes (`0.25`, `6700`), scientific notation beyond them (`1e300`,
/// `1e-300`) instead of hundreds of digits.
pub fn short(x: f64) -> String {
    let magnitude = x.abs();
    if magnitude == 0.0 || !magnitude.is_finite() || (1e-4..1e15).contains(&magnitude) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Checks that `value` is finite and strictly positive.
pub fn require_positive(field: &str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            field,
            format!("must be a positive number, got {}", short(value)),
        ))
    }
}

/// Checks that `value` is a plausible positive magnitude: finite, above
/// zero and at most `max` (a value beyond it is no car: a unit slip or a
/// typo), naming `field`.
pub fn require_plausible(field: &str, value: f64, max: f64) -> Result<()> {
    require_positive(field, value)?;
    if value <= max {
        Ok(())
    } else {
        Err(Error::invalid(
            field,
            format!("{value} is beyond the plausible maximum of {max}"),
        ))
    }
}

/// Checks that `value` is finite and not negative.
pub fn require_non_negative(field: &str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            field,
            format!("must be zero or positive, got {}", short(value)),
        ))
    }
}

/// Checks that `value` lies in the half-open range `[low, high)`.
pub fn require_in_range(field: &str, value: f64, low: f64, high: f64) -> Result<()> {
    if value.is_finite() && value >= low && value < high {
        Ok(())
    } else {
        Err(Error::invalid(
            field,
            format!(
                "must be at least {} and below {}, got {}",
                short(low),
                short(high),
                short(value)
            ),
        ))
    }
}

/// Checks that `value` is finite and at least `low`.
pub fn require_at_least(field: &str, value: f64, low: f64) -> Result<()> {
    if value.is_finite() && value >= low {
        Ok(())
    } else {
        Err(Error::invalid(
            field,
            format!("must be at least {}, got {}", short(low), short(value)),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn echoed_text_is_escaped() {
        assert_eq!(
            escaped("a\nb\u{1b}[31m\u{202e}".into()),
            "a\\nb\\u{1b}[31m\\u{202e}"
        );
        assert_eq!(escaped("5 °C — ok".into()), "5 °C — ok");
        let err = Error::invalid("sweep.axes.\ngine", "got `\r`").to_string();
        assert_eq!(err, "sweep.axes.\\ngine: got `\\r`");
    }

    #[test]
    fn numbers_in_messages_are_short() {
        assert_eq!(short(1e300), "1e300");
        assert_eq!(short(-1e-300), "-1e-300");
        assert_eq!(short(0.25), "0.25");
        assert_eq!(short(6700.0), "6700");
        assert_eq!(short(-0.0), "-0");
        assert_eq!(short(f64::NAN), "NaN");
        let err = require_positive("a.b", -1e300).unwrap_err().to_string();
        assert_eq!(err, "a.b: must be a positive number, got -1e300");
        let err = require_in_range("a.b", 1e-300, 0.5, 1e300)
            .unwrap_err()
            .to_string();
        assert_eq!(err, "a.b: must be at least 0.5 and below 1e300, got 1e-300");
    }
}

//! Numbers on the command line: every numeric flag is parsed here, so a bad value is a usage
//! error (exit 2) that names the flag and says the real limit ("at most 10000000"), never a
//! panic further on and never "must be a positive number" for a value that is positive but too
//! large. The user's text is echoed back shortened ([`shown`]): clap's own messages repeat a
//! value whole, which for a 300-digit number is a screenful.

use std::ffi::OsStr;
use std::fmt::Display;
use std::str::FromStr;

use clap::builder::TypedValueParser;
use clap::error::ErrorKind;

/// At most this many characters of a value are echoed back.
const SHOWN_CHARS: usize = 24;

/// `text` as an error message shows it: whole if short, else its start and its length.
pub fn shown(text: &str) -> String {
    let n = text.chars().count();
    if n <= SHOWN_CHARS {
        format!("`{text}`")
    } else {
        let head: String = text.chars().take(SHOWN_CHARS - 4).collect();
        format!("`{head}…` ({n} characters)")
    }
}

fn usage(cmd: &clap::Command, arg: Option<&clap::Arg>, message: String) -> clap::Error {
    let name = arg
        .and_then(|a| a.get_long().map(|l| format!("--{l}")))
        .or_else(|| arg.map(|a| a.get_id().to_string()))
        .unwrap_or_else(|| "value".into());
    clap::Error::raw(ErrorKind::ValueValidation, format!("{name}: {message}\n")).with_cmd(cmd)
}

fn utf8(value: &OsStr) -> Result<&str, String> {
    value
        .to_str()
        .map(str::trim)
        .ok_or_else(|| "is not valid UTF-8 text".to_string())
}

/// A finite `f64` in a range; the lower end is open when `above` is set ("more than 0").
#[derive(Clone, Copy, Debug)]
pub struct Float {
    lo: f64,
    hi: f64,
    above: bool,
}

/// A finite number in `lo..=hi`.
pub fn float(lo: f64, hi: f64) -> Float {
    Float {
        lo,
        hi,
        above: false,
    }
}

/// A finite number more than `lo` and at most `hi`.
pub fn float_above(lo: f64, hi: f64) -> Float {
    Float {
        lo,
        hi,
        above: true,
    }
}

impl Float {
    fn check(&self, s: &str) -> Result<f64, String> {
        let v: f64 = s
            .parse()
            .map_err(|_| format!("{} is not a number", shown(s)))?;
        if !v.is_finite() {
            return Err(format!(
                "{} is not a finite number: allowed {}",
                shown(s),
                self.range()
            ));
        }
        let low = if self.above {
            v <= self.lo
        } else {
            v < self.lo
        };
        if v > self.hi || low {
            let what = if low { "small" } else { "large" };
            return Err(format!(
                "{} is too {what}: allowed {}",
                shown(s),
                self.range()
            ));
        }
        Ok(v)
    }

    fn range(&self) -> String {
        let lo = if self.above { "more than" } else { "at least" };
        format!("{lo} {} and at most {}", self.lo, self.hi)
    }
}

impl TypedValueParser for Float {
    type Value = f64;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &OsStr,
    ) -> Result<f64, clap::Error> {
        utf8(value)
            .and_then(|s| self.check(s))
            .map_err(|m| usage(cmd, arg, m))
    }
}

/// An integer of type `T` in `lo..=hi`.
#[derive(Clone, Copy, Debug)]
pub struct Int<T> {
    lo: T,
    hi: T,
}

/// An integer in `lo..=hi`.
pub fn int<T>(lo: T, hi: T) -> Int<T> {
    Int { lo, hi }
}

impl<T> Int<T>
where
    T: FromStr<Err = std::num::ParseIntError> + PartialOrd + Display + Copy,
{
    fn check(&self, s: &str) -> Result<T, String> {
        use std::num::IntErrorKind;
        let digits = |t: &str| !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit());
        let range = format!("at least {} and at most {}", self.lo, self.hi);
        match s.parse::<T>() {
            Ok(v) if v > self.hi => Err(format!("{} is too large: allowed {range}", shown(s))),
            Ok(v) if v < self.lo => Err(format!("{} is too small: allowed {range}", shown(s))),
            Ok(v) => Ok(v),
            Err(e) => Err(match e.kind() {
                IntErrorKind::PosOverflow => format!("{} is too large: allowed {range}", shown(s)),
                IntErrorKind::NegOverflow => format!("{} is too small: allowed {range}", shown(s)),
                _ if s.strip_prefix('-').is_some_and(digits) => {
                    format!("{} must not be negative: allowed {range}", shown(s))
                }
                _ => format!("{} is not a whole number: allowed {range}", shown(s)),
            }),
        }
    }
}

impl<T> TypedValueParser for Int<T>
where
    T: FromStr<Err = std::num::ParseIntError> + PartialOrd + Display + Copy + Send + Sync + 'static,
{
    type Value = T;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &OsStr,
    ) -> Result<T, clap::Error> {
        utf8(value)
            .and_then(|s| self.check(s))
            .map_err(|m| usage(cmd, arg, m))
    }
}

/// A value parsed by `parse`, whose error message is shown as it is (after the flag's name).
#[derive(Clone, Copy)]
pub struct Text<T>(fn(&str) -> Result<T, String>);

/// A parser for values that are not plain numbers (e.g. `--shard K/N`).
pub fn with<T>(parse: fn(&str) -> Result<T, String>) -> Text<T> {
    Text(parse)
}

impl<T: Clone + Send + Sync + 'static> TypedValueParser for Text<T> {
    type Value = T;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &OsStr,
    ) -> Result<T, clap::Error> {
        utf8(value).and_then(self.0).map_err(|m| usage(cmd, arg, m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_values_are_shortened() {
        assert_eq!(shown("12.5"), "`12.5`");
        let s = shown(&"9".repeat(300));
        assert!(s.len() < 50 && s.contains("300 characters"), "{s}");
    }

    #[test]
    fn floats_say_their_limits() {
        let f = float_above(0.0, 1e7);
        assert_eq!(f.check("60"), Ok(60.0));
        assert!(f.check("1e12").unwrap_err().contains("at most 10000000"));
        assert!(f.check("0").unwrap_err().contains("more than 0"));
        assert!(f.check("NaN").unwrap_err().contains("not a finite number"));
        assert!(f.check("x").unwrap_err().contains("not a number"));
        assert!(
            float(0.01, 1e4)
                .check("1e-300")
                .unwrap_err()
                .contains("at least 0.01")
        );
    }

    #[test]
    fn integers_say_their_limits() {
        let i = int(1_u32, 1_000_000);
        assert_eq!(i.check("7"), Ok(7));
        assert!(
            i.check("4294967296")
                .unwrap_err()
                .contains("at most 1000000")
        );
        assert!(i.check("0").unwrap_err().contains("at least 1"));
        assert!(i.check("-3").unwrap_err().contains("negative"));
        assert!(i.check("2.5").unwrap_err().contains("not a whole number"));
    }
}

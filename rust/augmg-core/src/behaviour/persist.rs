//! Exact JSON numbers: `serde_json` (without its `float_roundtrip` feature) may read a
//! shortest-representation `f64` back one unit in the last place off, so a saved model would
//! not sample exactly as the original. Numbers are written as JSON numbers as usual; on reading,
//! every number token is first turned into a string and parsed with `str::parse::<f64>`, which
//! rounds correctly.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// An `f64` that reads back bit for bit (see the module notes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Exact(pub f64);

impl Serialize for Exact {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(self.0)
    }
}

impl<'de> Deserialize<'de> for Exact {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Text(String),
            Number(f64),
        }
        match Raw::deserialize(d)? {
            Raw::Number(v) => Ok(Exact(v)),
            Raw::Text(t) => t
                .parse::<f64>()
                .map(Exact)
                .map_err(|_| serde::de::Error::custom(format!("not a number: {t:?}"))),
        }
    }
}

/// Quotes every number token outside JSON strings, so that [`Exact`] parses its text.
pub(crate) fn quote_numbers(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + text.len() / 4);
    let mut chars = text.chars().peekable();
    let mut in_string = false;
    while let Some(c) = chars.next() {
        if in_string {
            out.push(c);
            if c == '\\' {
                if let Some(n) = chars.next() {
                    out.push(n);
                }
            } else if c == '"' {
                in_string = false;
            }
        } else if c == '"' {
            in_string = true;
            out.push(c);
        } else if c == '-' || c.is_ascii_digit() {
            out.push('"');
            out.push(c);
            while let Some(&n) = chars.peek() {
                if n.is_ascii_digit() || matches!(n, '.' | 'e' | 'E' | '+' | '-') {
                    out.push(n);
                    chars.next();
                } else {
                    break;
                }
            }
            out.push('"');
        } else {
            out.push(c);
        }
    }
    out
}

/// Values as [`Exact`].
pub(crate) fn exact(values: &[f64]) -> Vec<Exact> {
    values.iter().map(|&v| Exact(v)).collect()
}

/// Values from [`Exact`].
pub(crate) fn plain(values: &[Exact]) -> Vec<f64> {
    values.iter().map(|v| v.0).collect()
}

/// A count (`u64`) that also reads from a quoted number.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Count(pub u64);

impl Serialize for Count {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u64(self.0)
    }
}

impl<'de> Deserialize<'de> for Count {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Text(String),
            Number(u64),
        }
        match Raw::deserialize(d)? {
            Raw::Number(v) => Ok(Count(v)),
            Raw::Text(t) => t
                .parse::<u64>()
                .map(Count)
                .map_err(|_| serde::de::Error::custom(format!("not a count: {t:?}"))),
        }
    }
}

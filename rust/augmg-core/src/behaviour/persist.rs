//! Exact JSON numbers: `serde_json` (without its `float_roundtrip` feature) may read a
//! shortest-representation `f64` back one unit in the last place off, so a saved model would
//! not sample exactly as the original. Numbers are written as JSON numbers as usual; on reading,
//! every number token is first turned into a string and parsed with `str::parse::<f64>`, which
//! rounds correctly.

use std::str::FromStr;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A number that reads back bit for bit (see the module notes): written as a JSON number, read
/// from a number or from its quoted text (what [`quote_numbers`] makes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Textual<T>(pub T);

/// An `f64` that reads back bit for bit.
pub(crate) type Exact = Textual<f64>;
/// A count that also reads from a quoted number.
pub(crate) type Count = Textual<u64>;

impl<T: Serialize> Serialize for Textual<T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

impl<'de, T: Deserialize<'de> + FromStr> Deserialize<'de> for Textual<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw<T> {
            Text(String),
            Number(T),
        }
        match Raw::<T>::deserialize(d)? {
            Raw::Number(v) => Ok(Textual(v)),
            Raw::Text(t) => t
                .parse::<T>()
                .map(Textual)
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
    values.iter().map(|&v| Textual(v)).collect()
}

/// Values from [`Exact`].
pub(crate) fn plain(values: &[Exact]) -> Vec<f64> {
    values.iter().map(|v| v.0).collect()
}

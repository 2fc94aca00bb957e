//! A rule parameter as a scenario gives it ([`Param`]: a number or a uniform, normal or beta
//! law), its form check and its JSON forms. Validation against a range and sampling are in
//! `sampler.rs`.

use std::fmt;

use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use serde_json::Value;

/// A rule parameter: a fixed number, or a law drawn independently per grain.
///
/// JSON forms (serialisation writes the same forms back):
///
/// | form | JSON |
/// | --- | --- |
/// | fixed | `0.3` |
/// | uniform on \[lo, hi\] | `{"uniform": [lo, hi]}` |
/// | normal (truncated to the valid range) | `{"normal": {"mean": m, "std": s}}` |
/// | beta(a, b) scaled to \[lo, hi\] | `{"beta": {"a": a, "b": b, "lo": lo, "hi": hi}}` |
///
/// In the beta form `lo` and `hi` may be omitted (default 0 and 1); they are
/// always written back. Unknown fields are rejected.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Param {
    /// The same value for every grain.
    Fixed(f64),
    /// Uniform on `[lo, hi]`.
    Uniform {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// Normal with the given mean and standard deviation, truncated to the
    /// parameter's valid range.
    Normal {
        /// Mean of the untruncated normal.
        mean: f64,
        /// Standard deviation of the untruncated normal.
        std: f64,
    },
    /// `lo + (hi − lo)·Y` with `Y ~ Beta(a, b)` on \[0, 1\].
    Beta {
        /// First shape parameter (> 0): behaviour at `lo`.
        a: f64,
        /// Second shape parameter (> 0): behaviour at `hi`.
        b: f64,
        /// Lower end of the support.
        lo: f64,
        /// Upper end of the support.
        hi: f64,
    },
}

const PARAM_SHAPES: &str = "a number (e.g. 0.3), {\"uniform\": [lo, hi]}, \
    {\"normal\": {\"mean\": m, \"std\": s}} or \
    {\"beta\": {\"a\": a, \"b\": b, \"lo\": lo, \"hi\": hi}} (lo, hi default to 0, 1)";

/// The object forms of [`Param`], as serde sees them.
#[derive(Serialize, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
enum LawRepr {
    Uniform([f64; 2]),
    Normal {
        mean: f64,
        std: f64,
    },
    Beta {
        a: f64,
        b: f64,
        #[serde(default)]
        lo: f64,
        #[serde(default = "one")]
        hi: f64,
    },
}

fn one() -> f64 {
    1.0
}

impl Param {
    /// Whether every grain gets the same value (a fixed number, a uniform law
    /// with `lo == hi`, or a normal with `std == 0`), so callers can skip the
    /// RNG entirely.
    pub fn is_fixed(&self) -> bool {
        match *self {
            Param::Fixed(_) => true,
            Param::Uniform { lo, hi } => lo == hi,
            Param::Normal { std, .. } => std == 0.0,
            Param::Beta { .. } => false,
        }
    }

    /// Checks that the law is well formed, independently of any valid range.
    pub(super) fn check_form(&self) -> Result<(), String> {
        let finite = |what: &str, x: f64| {
            if x.is_finite() {
                Ok(())
            } else {
                Err(format!("{what} must be a finite number, got {x}"))
            }
        };
        match *self {
            Param::Fixed(x) => finite("the value", x),
            Param::Uniform { lo, hi } => {
                finite("uniform lo", lo)?;
                finite("uniform hi", hi)?;
                if lo > hi {
                    return Err(format!(
                        "uniform bounds must satisfy lo <= hi, got [{lo}, {hi}]; write \
                         {{\"uniform\": [{hi}, {lo}]}}"
                    ));
                }
                Ok(())
            }
            Param::Normal { mean, std } => {
                finite("normal mean", mean)?;
                finite("normal std", std)?;
                if std < 0.0 {
                    return Err(format!("normal std must be >= 0, got {std}"));
                }
                Ok(())
            }
            Param::Beta { a, b, lo, hi } => {
                for (what, x) in [
                    ("beta a", a),
                    ("beta b", b),
                    ("beta lo", lo),
                    ("beta hi", hi),
                ] {
                    finite(what, x)?;
                }
                if a <= 0.0 || b <= 0.0 {
                    return Err(format!(
                        "beta shape parameters must be > 0, got a = {a}, b = {b}"
                    ));
                }
                if lo >= hi {
                    return Err(format!(
                        "beta support must satisfy lo < hi, got [{lo}, {hi}]"
                    ));
                }
                Ok(())
            }
        }
    }

    /// Parses the JSON forms documented on [`Param`].
    pub(super) fn from_json(v: &Value) -> Result<Param, String> {
        let p = match v {
            Value::Number(n) => Param::Fixed(
                n.as_f64()
                    .ok_or_else(|| format!("number {n} is not representable as f64"))?,
            ),
            Value::Object(map) => {
                if map.len() != 1 {
                    let keys: Vec<&str> = map.keys().map(String::as_str).collect();
                    return Err(format!(
                        "a distribution is an object with exactly one key (uniform, normal or \
                         beta), got keys {keys:?}; expected {PARAM_SHAPES}"
                    ));
                }
                let repr: LawRepr = serde_json::from_value(v.clone())
                    .map_err(|e| format!("{e}; expected {PARAM_SHAPES}"))?;
                match repr {
                    LawRepr::Uniform([lo, hi]) => Param::Uniform { lo, hi },
                    LawRepr::Normal { mean, std } => Param::Normal { mean, std },
                    LawRepr::Beta { a, b, lo, hi } => Param::Beta { a, b, lo, hi },
                }
            }
            other => {
                return Err(format!(
                    "invalid parameter {other}: expected {PARAM_SHAPES}"
                ))
            }
        };
        p.check_form()?;
        Ok(p)
    }
}

impl fmt::Display for Param {
    /// The JSON form, e.g. `{"uniform":[0.1,0.4]}`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match serde_json::to_string(self) {
            Ok(s) => f.write_str(&s),
            Err(_) => write!(f, "{self:?}"),
        }
    }
}

impl Serialize for Param {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match *self {
            Param::Fixed(x) => s.serialize_f64(x),
            Param::Uniform { lo, hi } => LawRepr::Uniform([lo, hi]).serialize(s),
            Param::Normal { mean, std } => LawRepr::Normal { mean, std }.serialize(s),
            Param::Beta { a, b, lo, hi } => LawRepr::Beta { a, b, lo, hi }.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for Param {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Value::deserialize(d)?;
        Param::from_json(&v).map_err(D::Error::custom)
    }
}

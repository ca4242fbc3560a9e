//! serde_json writes NaN and ±∞ as `null` (JSON has no such numbers), so a report whose interval is open
//! or whose SD has no degrees of freedom would not read back as it was written. Fields that may hold
//! such a value take `#[serde(deserialize_with = "crate::doe::json_nan::f64_or_nan")]`: `null` reads
//! back as NaN, which every such field already documents as "not available".

use serde::{Deserialize, Deserializer};

/// A number, or NaN for `null`.
pub fn f64_or_nan<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

//! An edited preset written back into its own text: only the values that changed are rewritten, in
//! place, so the user's comments, order, blank lines and number spellings stay (a preset file is the
//! user's document, not a serialisation); a value the text did not hold (a default) is added to its table.

use crate::experiment::preset::{Preset, PresetError};

/// `text` with the values of `preset` wherever they differ from what `text` holds (defaults included).
pub fn with_values_of(text: &str, preset: &Preset) -> Result<String, PresetError> {
    let malformed = |message: String| PresetError::Malformed {
        file: "preset".to_string(),
        message,
    };
    let old = Preset::read_unchecked(text, "preset", &[])?;
    let old = toml::Table::try_from(&old).map_err(|e| malformed(e.to_string()))?;
    let new = toml::Table::try_from(preset).map_err(|e| malformed(e.to_string()))?;
    let mut doc: toml_edit::DocumentMut = text
        .parse()
        .map_err(|e: toml_edit::TomlError| malformed(e.to_string()))?;
    merge(doc.as_table_mut(), &old, &new).map_err(malformed)?;
    Ok(doc.to_string())
}

/// Writes into `doc` every leaf of `new` that differs from `old` (what `doc` means, defaults included).
fn merge(
    doc: &mut dyn toml_edit::TableLike,
    old: &toml::Table,
    new: &toml::Table,
) -> Result<(), String> {
    let empty = toml::Table::new();
    for (key, value) in new {
        let was = old.get(key);
        if was == Some(value) {
            continue;
        }
        if let toml::Value::Table(sub) = value {
            let old_sub = match was {
                Some(toml::Value::Table(t)) => t,
                _ => &empty,
            };
            if doc
                .get(key)
                .and_then(toml_edit::Item::as_table_like)
                .is_none()
            {
                let mut t = toml_edit::Table::new();
                t.set_implicit(true);
                doc.insert(key, toml_edit::Item::Table(t));
            }
            let Some(inner) = doc
                .get_mut(key)
                .and_then(toml_edit::Item::as_table_like_mut)
            else {
                return Err(format!("{key} is not a table"));
            };
            merge(inner, old_sub, sub)?;
            continue;
        }
        let mut written = edit_value(value)?;
        if let Some(v) = doc.get(key).and_then(toml_edit::Item::as_value) {
            // The comment after the value and the spacing around it stay.
            *written.decor_mut() = v.decor().clone();
        }
        doc.insert(key, toml_edit::Item::Value(written));
    }
    for key in old.keys() {
        if !new.contains_key(key) {
            doc.remove(key);
        }
    }
    Ok(())
}

/// A value as the text writes it: reals as short as they read back exactly (an exponent for very large
/// or small magnitudes, `2e8` rather than `200000000.0`), with a point or an exponent so they stay reals.
fn edit_value(value: &toml::Value) -> Result<toml_edit::Value, String> {
    let text = match value {
        toml::Value::Float(v) => real_text(*v),
        other => other.to_string(),
    };
    text.parse::<toml_edit::Value>()
        .map_err(|e| format!("cannot write {text}: {e}"))
}

fn real_text(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && a.is_finite() && !(1e-4..1e6).contains(&a) {
        return format!("{v:e}");
    }
    let s = format!("{v}");
    if s.contains(['.', 'e', 'n', 'i']) {
        s
    } else {
        format!("{s}.0")
    }
}

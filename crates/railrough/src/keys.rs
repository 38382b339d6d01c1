//! `keys`: every key of a model file (and of the `[vehicle]` and `[track]` tables of a
//! simulation file) with its unit, allowed range, the track models that take it and what
//! it means, from the reader's own key table ([`railrough_io::MODEL_KEYS`]).

use railrough_io::MODEL_KEYS;
use serde::Serialize;

/// One model-file key.
#[derive(Debug, Clone, Serialize)]
pub struct KeyReport {
    /// `vehicle` or `track`.
    pub table: &'static str,
    pub key: &'static str,
    /// SI unit ("N/m", "kg", "-" for a count or a name).
    pub unit: &'static str,
    /// The range the reader enforces, in words.
    pub range: String,
    /// The track models that take the key.
    pub models: &'static str,
    /// Whether the key is required, optional, or has a default.
    pub presence: &'static str,
    pub meaning: &'static str,
}

/// Every model-file key: the JSON document of `railrough keys --json`.
#[derive(Debug, Clone, Serialize)]
pub struct KeysReport {
    pub keys: Vec<KeyReport>,
}

impl Default for KeysReport {
    fn default() -> Self {
        KeysReport::new()
    }
}

impl KeysReport {
    /// Every key of the model reader, in its order (table by table).
    pub fn new() -> KeysReport {
        KeysReport {
            keys: MODEL_KEYS
                .iter()
                .map(|k| {
                    let (unit, range) = k.unit_and_range();
                    KeyReport {
                        table: k.table,
                        key: k.key,
                        unit,
                        range,
                        models: k.models,
                        presence: k.presence,
                        meaning: k.meaning,
                    }
                })
                .collect(),
        }
    }

    /// The keys as aligned text tables, one per model-file table.
    pub fn summary_text(&self) -> String {
        let width = |f: &dyn Fn(&KeyReport) -> usize| self.keys.iter().map(f).max().unwrap_or(0);
        let key_w = width(&|k| k.key.len()).max("key".len());
        let unit_w = width(&|k| k.unit.len()).max("unit".len());
        let range_w = width(&|k| k.range.len()).max("range".len());
        let models_w = width(&|k| k.models.len()).max("track models".len());
        let mut out = String::from(
            "Model file keys (TOML, SI units). Track models: euler-winkler (default), discrete, \
             two-layer.\n",
        );
        let mut table = "";
        for k in &self.keys {
            if k.table != table {
                table = k.table;
                out.push_str(&format!(
                    "\n[{table}]\n  {:key_w$}  {:unit_w$}  {:range_w$}  {:models_w$}  presence; meaning\n",
                    "key", "unit", "range", "track models"
                ));
            }
            out.push_str(&format!(
                "  {:key_w$}  {:unit_w$}  {:range_w$}  {:models_w$}  {}; {}\n",
                k.key, k.unit, k.range, k.models, k.presence, k.meaning
            ));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_lists_every_key_once_with_its_unit() {
        let r = KeysReport::new();
        let t = r.summary_text();
        assert_eq!(r.keys.len(), MODEL_KEYS.len());
        for k in &r.keys {
            let lines: Vec<&str> = t
                .lines()
                .filter(|l| l.split_whitespace().next() == Some(k.key))
                .collect();
            assert_eq!(lines.len(), 1, "{}", k.key);
            assert!(lines[0].contains(k.unit), "{}", lines[0]);
            assert!(lines[0].contains(&k.range), "{}", lines[0]);
        }
    }
}

//! The candidate constructions: the full factorial of `KEY=V1,V2,...` axes
//! over a base configuration. A key is any dotted config key
//! (`pellet.sphere_radius_mm`); each candidate is the base with the key
//! set, checked by the config's own validation.

use serde::Serialize;

use super::CalibrationError;
use crate::dem::CompressionConfig;

/// One axis of the grid: a config key and its values.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GridAxis {
    /// Dotted key, e.g. `pellet.bond_distance_factor`.
    pub key: String,
    /// Values to try.
    pub values: Vec<f64>,
}

impl GridAxis {
    /// Parses `KEY=V1,V2,...`.
    pub fn parse(text: &str) -> Result<Self, CalibrationError> {
        let bad = |why: &str| CalibrationError::Options(format!("--grid {text:?}: {why}"));
        let (key, vals) = text
            .split_once('=')
            .ok_or_else(|| bad("expected KEY=V1,V2,..."))?;
        let key = key.trim();
        if key.split('.').any(|p| p.is_empty()) {
            return Err(bad(
                "the key must be a dotted config key such as pellet.sphere_radius_mm",
            ));
        }
        let values = vals
            .split(',')
            .map(|v| v.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect::<Option<Vec<f64>>>()
            .ok_or_else(|| bad("every value must be a finite number"))?;
        if values.is_empty() {
            return Err(bad("no value"));
        }
        Ok(GridAxis {
            key: key.to_string(),
            values,
        })
    }
}

/// One candidate: its name (`key=value` pairs) and configuration.
#[derive(Debug, Clone, Serialize)]
pub struct Candidate {
    /// A file-name-safe name, e.g. `sphere_radius_mm-0.5_bond_distance_factor-1.1`.
    pub name: String,
    /// The settings it varies, `(key, value)`.
    pub settings: Vec<(String, f64)>,
    /// The configuration.
    #[serde(skip)]
    pub config: CompressionConfig,
}

/// `base` with `key` set to `value` (through the config's TOML form, so any
/// key the config file accepts works, and a key it refuses is refused).
pub fn set(
    base: &CompressionConfig,
    key: &str,
    value: f64,
) -> Result<CompressionConfig, CalibrationError> {
    let bad = |why: String| CalibrationError::Options(format!("--grid {key}={value}: {why}"));
    let mut doc = toml::Value::try_from(base).map_err(|e| bad(e.to_string()))?;
    let mut node = &mut doc;
    let parts: Vec<&str> = key.split('.').collect();
    for p in &parts[..parts.len() - 1] {
        let table = node
            .as_table_mut()
            .ok_or_else(|| bad(format!("`{p}` is not a table")))?;
        node = table
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()));
    }
    let last = parts[parts.len() - 1];
    let table = node
        .as_table_mut()
        .ok_or_else(|| bad(format!("`{last}` is not in a table")))?;
    table.insert(last.to_string(), toml::Value::Float(value));
    let c: CompressionConfig = doc
        .try_into()
        .map_err(|e: toml::de::Error| bad(e.to_string()))?;
    c.validate()
        .map_err(|e| bad(crate::error_chain::error_chain(&e)))?;
    Ok(c)
}

/// The full factorial of `axes` over `base`, the first axis varying slowest.
pub fn candidates(
    base: &CompressionConfig,
    axes: &[GridAxis],
) -> Result<Vec<Candidate>, CalibrationError> {
    let mut out = vec![Candidate {
        name: String::new(),
        settings: Vec::new(),
        config: base.clone(),
    }];
    for axis in axes {
        let mut next = Vec::new();
        for c in &out {
            for &v in &axis.values {
                let mut settings = c.settings.clone();
                settings.push((axis.key.clone(), v));
                next.push(Candidate {
                    name: String::new(),
                    settings,
                    config: set(&c.config, &axis.key, v)?,
                });
            }
        }
        out = next;
    }
    for c in &mut out {
        c.name = if c.settings.is_empty() {
            "base".into()
        } else {
            c.settings
                .iter()
                .map(|(k, v)| format!("{}-{v}", k.rsplit('.').next().unwrap_or(k)))
                .collect::<Vec<_>>()
                .join("_")
        };
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_grid_is_the_full_factorial_and_bad_keys_are_named() {
        let axes = [
            GridAxis::parse("pellet.sphere_radius_mm=0.45,0.5").unwrap(),
            GridAxis::parse("pellet.bond_distance_factor=1.05,1.1,1.15").unwrap(),
        ];
        let c = candidates(&CompressionConfig::default(), &axes).unwrap();
        assert_eq!(c.len(), 6);
        assert_eq!(c[0].name, "sphere_radius_mm-0.45_bond_distance_factor-1.05");
        assert_eq!(c[5].config.pellet.sphere_radius_mm, 0.5);
        assert_eq!(c[5].config.pellet.bond_distance_factor, 1.15);
        let e = set(&CompressionConfig::default(), "pellet.radius_typo", 1.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("radius_typo"), "{e}");
        let e = set(
            &CompressionConfig::default(),
            "pellet.packing_fraction",
            0.9,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("packing_fraction"), "{e}");
        assert!(GridAxis::parse("pellet.x").is_err());
        assert!(GridAxis::parse("pellet.x=a").is_err());
    }
}

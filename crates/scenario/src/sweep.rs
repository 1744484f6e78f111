//! A sweep: one base config and the points that vary it (`longwall sweep SWEEP.toml`). This
//! module owns the sweep file's schema, how `[vary]` and a CSV of points expand into points, and
//! how a point's dotted keys are set on a config. The service runs the points; nothing here
//! touches a file: the sweep file and the CSV come in as text.
//!
//! ```toml
//! preset = "paper-rig"            # or: config = "base.toml" (relative to the sweep file)
//! points = "design.csv"           # optional: one point per row, a column per dotted key
//! jobs = 2                        # optional: points run at once [default: the cores]
//! [vary]                          # the cartesian product of these (with each CSV row)
//! "controller.pi.kp_v_per_m" = [600.0, 1000.0]
//! "cooperation.governor.bandwidth_per_s" = { linspace = [4.0, 12.0, 5] }
//! seed = { seeds = 4 }            # seeds 1..=4; { seeds = 4, from = 10 } is 10..=13
//! ```

use std::collections::BTreeMap;

use serde::Deserialize;
use toml::Value;

use crate::config::{Config, ConfigError, ValidConfig};

/// Why a sweep is refused before anything runs, naming the key or the point at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    #[error("sweep file is not valid: {0}")]
    Parse(String),
    #[error("sweep file: give the base as `preset = \"NAME\"` or `config = \"FILE\"`, not both")]
    TwoBases,
    #[error("`[vary]` key `{key}`: {message}")]
    Vary { key: String, message: String },
    #[error("points CSV, {place}: {message}")]
    Csv { place: String, message: String },
    #[error(
        "the sweep has no points: give `[vary]` with at least one key, or `points = \"FILE.csv\"`"
    )]
    NoPoints,
    #[error("key `{key}` is given twice (in `[vary]` and in the points CSV, or twice in the CSV)")]
    TwiceGiven { key: String },
    #[error("point {point} ({values}): key `{key}`: {message}")]
    Key {
        point: usize,
        values: String,
        key: String,
        message: String,
    },
    #[error("point {point} ({values}): {source}")]
    Invalid {
        point: usize,
        values: String,
        source: ConfigError,
    },
    #[error("`jobs` must be at least 1")]
    NoJobs,
}

/// The sweep file as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// A preset to start every point from.
    #[serde(default)]
    pub preset: Option<String>,
    /// A config file to start every point from (the service resolves its path).
    #[serde(default)]
    pub config: Option<String>,
    /// A CSV of points (the service reads it): a header of dotted keys, a row per point.
    #[serde(default)]
    pub points: Option<String>,
    /// How many points run at once.
    #[serde(default)]
    pub jobs: Option<usize>,
    /// Dotted key → a list, `{ linspace = [a, b, n] }` or `{ seeds = n, from = 1 }`.
    #[serde(default)]
    pub vary: BTreeMap<String, Value>,
}

/// One point: the value of every varied key, in the sweep's key order.
pub type Point = Vec<(String, Value)>;

impl SweepFile {
    pub fn from_toml(text: &str) -> Result<Self, SweepError> {
        let file: Self = toml::from_str(text).map_err(|e| SweepError::Parse(e.to_string()))?;
        if file.preset.is_some() && file.config.is_some() {
            return Err(SweepError::TwoBases);
        }
        if file.jobs == Some(0) {
            return Err(SweepError::NoJobs);
        }
        Ok(file)
    }

    /// Every point: each row of `csv` (when the file names one) with each combination of
    /// `[vary]`, the CSV's rows outermost and `[vary]`'s keys in order, the last fastest.
    pub fn points(&self, csv: Option<&str>) -> Result<Vec<Point>, SweepError> {
        let rows = match csv {
            Some(text) => parse_points_csv(text)?,
            None => vec![Vec::new()],
        };
        let mut axes = Vec::with_capacity(self.vary.len());
        for (key, spec) in &self.vary {
            if rows
                .first()
                .is_some_and(|r| r.iter().any(|(k, _)| k == key))
            {
                return Err(SweepError::TwiceGiven { key: key.clone() });
            }
            axes.push((key.clone(), expand(key, spec)?));
        }
        if axes.is_empty() && csv.is_none() {
            return Err(SweepError::NoPoints);
        }
        let mut points = Vec::new();
        for row in rows {
            let mut combos: Vec<Point> = vec![row];
            for (key, values) in &axes {
                combos = combos
                    .into_iter()
                    .flat_map(|p| {
                        values.iter().map(move |v| {
                            let mut q = p.clone();
                            q.push((key.clone(), v.clone()));
                            q
                        })
                    })
                    .collect();
            }
            points.extend(combos);
        }
        Ok(points)
    }
}

/// The values of one `[vary]` key.
fn expand(key: &str, spec: &Value) -> Result<Vec<Value>, SweepError> {
    let bad = |message: String| SweepError::Vary {
        key: key.to_owned(),
        message,
    };
    let values = match spec {
        Value::Array(list) => list.clone(),
        Value::Table(t) if t.contains_key("linspace") => {
            if t.len() != 1 {
                return Err(bad(
                    "a linspace is `{ linspace = [start, stop, count] }`".into()
                ));
            }
            linspace(&t["linspace"]).map_err(bad)?
        }
        Value::Table(t) if t.contains_key("seeds") => {
            if t.keys().any(|k| k != "seeds" && k != "from") {
                return Err(bad("seeds are `{ seeds = count, from = first }`".into()));
            }
            let count =
                non_negative(&t["seeds"]).ok_or_else(|| bad("`seeds` must be a count".into()))?;
            let from = match t.get("from") {
                Some(v) => non_negative(v)
                    .ok_or_else(|| bad("`from` must be a seed (an integer ≥ 0)".into()))?,
                None => 1,
            };
            (from..from.saturating_add(count))
                .map(|s| Value::Integer(s as i64))
                .collect()
        }
        other => {
            return Err(bad(format!(
                "expected a list, `{{ linspace = [start, stop, count] }}` or `{{ seeds = count }}`, got {other}"
            )));
        }
    };
    if values.is_empty() {
        return Err(bad("the list is empty: give at least one value".into()));
    }
    Ok(values)
}

fn non_negative(v: &Value) -> Option<u64> {
    v.as_integer().and_then(|i| u64::try_from(i).ok())
}

fn linspace(spec: &Value) -> Result<Vec<Value>, String> {
    let number = |v: &Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
    let Some(parts) = spec.as_array().filter(|a| a.len() == 3) else {
        return Err("a linspace is `{ linspace = [start, stop, count] }`".into());
    };
    let (Some(a), Some(b), Some(n)) = (number(&parts[0]), number(&parts[1]), parts[2].as_integer())
    else {
        return Err("a linspace is `{ linspace = [start, stop, count] }` of numbers".into());
    };
    if !(a.is_finite() && b.is_finite()) || n < 1 {
        return Err(format!(
            "linspace [{a}, {b}, {n}]: finite ends and a count ≥ 1"
        ));
    }
    if n == 1 {
        return Ok(vec![Value::Float(a)]);
    }
    let step = (b - a) / (n - 1) as f64;
    // The last point is the stop itself, not a + (n − 1)·step rounded.
    Ok((0..n)
        .map(|i| Value::Float(if i == n - 1 { b } else { a + i as f64 * step }))
        .collect())
}

/// A CSV of points: a header of dotted keys, then one row per point; a cell is an integer, a
/// float, `true`/`false`, or else a string (quotes around it are dropped).
pub fn parse_points_csv(text: &str) -> Result<Vec<Point>, SweepError> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let Some((_, header)) = lines.next() else {
        return Err(SweepError::Csv {
            place: "line 1".into(),
            message: "no header: the first line names the keys".into(),
        });
    };
    let keys: Vec<String> = header.split(',').map(|k| unquote(k).to_owned()).collect();
    for (i, k) in keys.iter().enumerate() {
        if k.is_empty() {
            return Err(SweepError::Csv {
                place: format!("header, column {}", i + 1),
                message: "an empty key".into(),
            });
        }
        if keys[..i].contains(k) {
            return Err(SweepError::TwiceGiven { key: k.clone() });
        }
    }
    let mut points = Vec::new();
    for (n, line) in lines {
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != keys.len() {
            return Err(SweepError::Csv {
                place: format!("line {}", n + 1),
                message: format!("{} cells under a header of {}", cells.len(), keys.len()),
            });
        }
        let mut point = Point::with_capacity(keys.len());
        for (key, cell) in keys.iter().zip(cells) {
            let cell = unquote(cell);
            if cell.is_empty() {
                return Err(SweepError::Csv {
                    place: format!("line {}, `{key}`", n + 1),
                    message: "an empty cell".into(),
                });
            }
            point.push((key.clone(), cell_value(cell)));
        }
        points.push(point);
    }
    if points.is_empty() {
        return Err(SweepError::Csv {
            place: "the file".into(),
            message: "a header and no points".into(),
        });
    }
    Ok(points)
}

fn unquote(s: &str) -> &str {
    let s = s.trim();
    s.strip_prefix('"')
        .and_then(|t| t.strip_suffix('"'))
        .unwrap_or(s)
}

fn cell_value(cell: &str) -> Value {
    if let Ok(i) = cell.parse::<i64>() {
        Value::Integer(i)
    } else if let Ok(x) = cell.parse::<f64>() {
        Value::Float(x)
    } else if let Ok(b) = cell.parse::<bool>() {
        Value::Boolean(b)
    } else {
        Value::String(cell.to_owned())
    }
}

/// `key = value, ...` of a point, for messages and tables.
pub fn describe(point: &Point) -> String {
    point
        .iter()
        .map(|(k, v)| format!("{k} = {}", show(v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A value as a table cell: a string without its quotes, anything else as TOML writes it.
pub fn show(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The base config with point `index`'s keys set, validated. A key the config has no field for
/// is refused, as is a value of the wrong type or outside its range (the message names both).
pub fn apply(base: &Config, index: usize, point: &Point) -> Result<ValidConfig, SweepError> {
    let values = describe(point);
    let key_error = |key: &str, message: String| SweepError::Key {
        point: index,
        values: values.clone(),
        key: key.to_owned(),
        message,
    };
    let mut doc = Value::try_from(base).map_err(|e| key_error("(base)", e.to_string()))?;
    for (key, value) in point {
        set(&mut doc, key, value.clone()).map_err(|m| key_error(key, m))?;
    }
    let config: Config = doc.try_into().map_err(|e: toml::de::Error| {
        let message = e.message().to_owned();
        let first = point.first().map_or("", |(k, _)| k.as_str());
        // An unknown field or a wrong type: name the key it most likely came from.
        let key = point
            .iter()
            .map(|(k, _)| k.as_str())
            .find(|k| {
                k.rsplit('.')
                    .next()
                    .is_some_and(|leaf| message.contains(leaf))
            })
            .unwrap_or(first);
        key_error(key, message)
    })?;
    config.validate().map_err(|source| SweepError::Invalid {
        point: index,
        values,
        source,
    })
}

/// Set `doc[key]` for a dotted key (a segment that is a number indexes an array, as in
/// `overrides.0.extra_resistance_n`). A missing leaf or section is added (the config decides
/// whether it has such a field). A number takes the type already there.
fn set(doc: &mut Value, key: &str, value: Value) -> Result<(), String> {
    let segments: Vec<&str> = key.split('.').collect();
    if segments.iter().any(|s| s.is_empty()) {
        return Err("an empty segment in the dotted key".into());
    }
    let (leaf, path) = segments.split_last().ok_or("an empty key")?;
    let mut at = doc;
    for (i, seg) in path.iter().enumerate() {
        let here = segments[..=i].join(".");
        at = match at {
            // A section the base leaves out (it prints only what is set, as `[economy]` when
            // off) is added; whether the config has it is for the config to say.
            Value::Table(t) => t
                .entry(seg.to_string())
                .or_insert_with(|| Value::Table(toml::Table::new())),
            Value::Array(a) => {
                let n: usize = seg
                    .parse()
                    .map_err(|_| format!("`{here}`: an array takes an index"))?;
                let len = a.len();
                a.get_mut(n)
                    .ok_or_else(|| format!("`{here}`: index {n} of {len} entries"))?
            }
            _ => return Err(format!("`{here}` is a value, not a section")),
        };
    }
    let slot = match at {
        Value::Table(t) => t.entry(leaf.to_string()),
        _ => return Err(format!("the parent of `{leaf}` is not a section")),
    };
    let value = match (&slot, value) {
        (toml::map::Entry::Occupied(o), Value::Integer(i)) if o.get().is_float() => {
            Value::Float(i as f64)
        }
        (toml::map::Entry::Occupied(o), Value::Float(x))
            if o.get().is_integer() && x.fract() == 0.0 && x.abs() < 9.0e15 =>
        {
            Value::Integer(x as i64)
        }
        (_, v) => v,
    };
    match slot {
        toml::map::Entry::Occupied(mut o) => {
            o.insert(value);
        }
        toml::map::Entry::Vacant(v) => {
            v.insert(value);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;

//! One trace row per support per recorded tick (docs/architecture.md, "The run directory"): the true plant
//! state at exactly t_s, what the controller had then, and the command it computed.
//!
//! The columns are one table (`columns!`): the header, the writer and the reader come from it.
//! Columns are only ever added at the end (the pinned paper traces hash the first 18).

use std::fmt::Write;

/// How a column's value is written and read: a real as Rust's shortest round-trip text, an
/// index as an unsigned integer, a flag as 0 or 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Real,
    Index,
    Flag,
}

/// One column of trace.csv: its name, its kind, and where its value lives in a [`TraceRow`]
/// (as f64: an index below 2^53 and a flag as 0 or 1 are exact).
struct Column {
    name: &'static str,
    kind: Kind,
    get: fn(&TraceRow) -> f64,
    set: fn(&mut TraceRow, f64),
}

/// The one table of the trace's columns, in file order: the header, the writer and the reader
/// all come from it.
macro_rules! columns {
    ($first:literal $fkind:ident $ffield:ident $([$fi:literal])?
     $(, $name:literal $kind:ident $field:ident $([$i:literal])?)* $(,)?) => {
        /// trace.csv's header line (without its newline).
        pub const HEADER: &str = concat!($first $(, ",", $name)*);

        const COLUMNS: &[Column] = &[
            columns!(@column $first $fkind $ffield $([$fi])?),
            $(columns!(@column $name $kind $field $([$i])?),)*
        ];
    };
    (@column $name:literal $kind:ident $field:ident $([$i:literal])?) => {
        Column {
            name: $name,
            kind: Kind::$kind,
            get: |r| columns!(@get $kind r.$field $([$i])?),
            set: |r, x| columns!(@set $kind x, r.$field $([$i])?),
        }
    };
    (@get Real $v:expr) => { $v };
    (@get Index $v:expr) => { $v as f64 };
    (@get Flag $v:expr) => { f64::from(u8::from($v)) };
    (@set Real $x:ident, $v:expr) => { $v = $x };
    (@set Index $x:ident, $v:expr) => { $v = $x as usize };
    (@set Flag $x:ident, $v:expr) => { $v = $x != 0.0 };
}

columns! {
    "t_s" Real t_s,
    "support" Index support,
    "yd_m" Real yd_m,
    "y_m" Real y_m,
    "y_meas_m" Real y_meas_m,
    "v_mps" Real v_mps,
    "a_mps2" Real a_mps2,
    "z1" Real z[0],
    "z2" Real z[1],
    "z3" Real z[2],
    "z4" Real z[3],
    "phi" Real phi,
    "phi_hat" Real phi_hat,
    "u_v" Real u_v,
    "p1_pa" Real p1_pa,
    "p2_pa" Real p2_pa,
    "fc_n" Real fc_n,
    "active" Flag active,
    "theta_deg" Real theta_deg,
    "yr_m" Real yr_m,
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TraceRow {
    pub t_s: f64,
    pub support: usize,
    pub yd_m: f64,
    pub y_m: f64,
    pub y_meas_m: f64,
    pub v_mps: f64,
    pub a_mps2: f64,
    pub z: [f64; 4],
    /// True lumped disturbance Φ = y⃛ − g1·u (m/s³), against the controller's nominal g1.
    pub phi: f64,
    pub phi_hat: f64,
    pub u_v: f64,
    pub p1_pa: f64,
    pub p2_pa: f64,
    pub fc_n: f64,
    pub active: bool,
    /// The pan chain's bend at this support's node, degrees (0 at the ends, 0 without a chain).
    pub theta_deg: f64,
    /// The reference the controller tracked: the plan as the governor shaped it (y_d itself
    /// while the support keeps to plan; y_d for a support without a controller that tick), m.
    pub yr_m: f64,
}

impl TraceRow {
    /// Append the row as CSV with a newline. f64 uses Rust's shortest round-trip formatting, so
    /// the text (and its hash) is a function of the bits alone.
    pub fn write_csv(&self, out: &mut String) {
        for (i, c) in COLUMNS.iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            let x = (c.get)(self);
            // Writing into a String cannot fail.
            let _ = match c.kind {
                Kind::Real => write!(out, "{x}"),
                Kind::Index => write!(out, "{}", x as usize),
                Kind::Flag => write!(out, "{}", u8::from(x != 0.0)),
            };
        }
        out.push('\n');
    }
}

/// A trace.csv that cannot be read back, naming the line (1-based, header = line 1).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TraceError {
    #[error("trace.csv line 1: not this build's header (expected `{HEADER}`)")]
    Header,
    #[error("trace.csv line {line}: field {field} ({name}) is not a number: `{text}`")]
    Field {
        line: usize,
        field: usize,
        name: &'static str,
        text: String,
    },
    #[error("trace.csv line {line}: {found} fields, the header has {expected}")]
    Width {
        line: usize,
        found: usize,
        expected: usize,
    },
}

impl TraceRow {
    /// Read back a row [`Self::write_csv`] wrote (`line` is its 1-based line number, for errors).
    pub fn parse_csv(text: &str, line: usize) -> Result<Self, TraceError> {
        let fields: Vec<&str> = text.split(',').collect();
        if fields.len() != COLUMNS.len() {
            return Err(TraceError::Width {
                line,
                found: fields.len(),
                expected: COLUMNS.len(),
            });
        }
        let mut row = Self::default();
        for (i, (c, text)) in COLUMNS.iter().zip(&fields).enumerate() {
            let value = match c.kind {
                Kind::Index => text.parse::<usize>().ok().map(|n| n as f64),
                Kind::Real | Kind::Flag => text.parse::<f64>().ok(),
            };
            let x = value.ok_or_else(|| TraceError::Field {
                line,
                field: i + 1,
                name: c.name,
                text: (*text).to_owned(),
            })?;
            (c.set)(&mut row, x);
        }
        Ok(row)
    }

    /// Every row of a trace.csv text, after checking its header.
    pub fn parse_trace(text: &str) -> Result<Vec<Self>, TraceError> {
        let mut lines = text.lines();
        if lines.next() != Some(HEADER) {
            return Err(TraceError::Header);
        }
        lines
            .enumerate()
            .map(|(i, l)| Self::parse_csv(l, i + 2))
            .collect()
    }
}

/// One column's value, as the trace holds it: for writers of other formats (the MCAP export).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TraceValue {
    Real(f64),
    Index(usize),
    Flag(bool),
}

impl TraceRow {
    /// Every column's name and value, in the trace's column order.
    pub fn values(&self) -> impl Iterator<Item = (&'static str, TraceValue)> + '_ {
        COLUMNS.iter().map(|c| {
            let x = (c.get)(self);
            let value = match c.kind {
                Kind::Real => TraceValue::Real(x),
                Kind::Index => TraceValue::Index(x as usize),
                Kind::Flag => TraceValue::Flag(x != 0.0),
            };
            (c.name, value)
        })
    }

    /// Every column's name and JSON Schema type (`number`, `integer`, `boolean`), in the
    /// trace's column order: a real may also be null, for a NaN.
    pub fn column_types() -> impl Iterator<Item = (&'static str, &'static str)> {
        COLUMNS.iter().map(|c| {
            let kind = match c.kind {
                Kind::Real => "number",
                Kind::Index => "integer",
                Kind::Flag => "boolean",
            };
            (c.name, kind)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_read_back_exactly_as_written() {
        let row = TraceRow {
            t_s: 1.234,
            support: 7,
            yd_m: 0.1,
            y_m: -0.0,
            y_meas_m: f64::NAN,
            v_mps: 1e-300,
            a_mps2: -3.5,
            z: [1.0, 2.0, 3.0, 4.0],
            phi: 5.5,
            phi_hat: -6.25,
            u_v: 9.99,
            p1_pa: 1.2e6,
            p2_pa: 3.4e5,
            fc_n: -12.0,
            active: true,
            theta_deg: 0.25,
            yr_m: 0.0999,
        };
        let mut text = format!("{HEADER}\n");
        row.write_csv(&mut text);
        let mut again = String::new();
        let back = TraceRow::parse_trace(&text).expect("parses");
        back[0].write_csv(&mut again);
        assert_eq!(format!("{HEADER}\n{again}"), text, "the same bytes again");
        assert!(back[0].y_meas_m.is_nan() && back[0].y_m.is_sign_negative());
        let err = TraceRow::parse_trace(&format!("{HEADER}\n1,2,x\n")).expect_err("short");
        assert!(err.to_string().contains("line 2"), "{err}");
        let bad = text.replace("9.99", "nine");
        let err = TraceRow::parse_trace(&bad).expect_err("not a number");
        assert!(err.to_string().contains("u_v"), "{err}");
        assert_eq!(TraceRow::parse_trace("t_s\n"), Err(TraceError::Header));
    }

    /// The named values are the columns of the header, in its order, with the row's values.
    #[test]
    fn values_follow_the_header() {
        let row = TraceRow {
            t_s: 2.5,
            support: 3,
            active: true,
            yr_m: f64::NAN,
            ..TraceRow::default()
        };
        let names: Vec<&str> = row.values().map(|(n, _)| n).collect();
        assert_eq!(names.join(","), HEADER);
        let types: Vec<&str> = TraceRow::column_types().map(|(n, _)| n).collect();
        assert_eq!(types, names);
        let value = |name: &str| {
            row.values()
                .find(|(n, _)| *n == name)
                .map(|(_, v)| v)
                .expect("a column")
        };
        assert_eq!(value("t_s"), TraceValue::Real(2.5));
        assert_eq!(value("support"), TraceValue::Index(3));
        assert_eq!(value("active"), TraceValue::Flag(true));
        assert!(matches!(value("yr_m"), TraceValue::Real(x) if x.is_nan()));
    }
}

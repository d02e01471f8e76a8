//! Recorded QPs on disk: one JSON object per line (JSON Lines), documented in the crate README
//! ("QP export format"). Matrices are arrays of rows; an absent bound (infinite) is `null`.

use super::QpProblem;
use crate::WbcError;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use std::io::{BufRead, Write};

/// Value of the `format` key of every record.
pub const FORMAT_VERSION: &str = "cell-wbc-qp/1";

/// One recorded problem with the solution the controller used.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedQp {
    /// Scenario it came from.
    pub scenario: String,
    /// Control tick index.
    pub tick: usize,
    /// Simulated time (s).
    pub time_s: f64,
    /// Names of the variables (`vdot:<joint>`, `lambda:<foot>:<corner>:<generator>`), one per column.
    pub variables: Vec<String>,
    /// The problem.
    pub problem: QpProblem,
    /// Solver that produced `x`.
    pub solver: String,
    /// Its solution.
    pub x: DVector<f64>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Record {
    format: String,
    scenario: String,
    tick: usize,
    time_s: f64,
    n: usize,
    variables: Vec<String>,
    #[serde(rename = "H")]
    h: Vec<Vec<f64>>,
    g: Vec<f64>,
    #[serde(rename = "A_eq")]
    a_eq: Vec<Vec<f64>>,
    b_eq: Vec<f64>,
    #[serde(rename = "C")]
    c: Vec<Vec<f64>>,
    c_lower: Vec<Option<f64>>,
    c_upper: Vec<Option<f64>>,
    solution: Solution,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Solution {
    solver: String,
    x: Vec<f64>,
    objective: f64,
    max_violation: f64,
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

fn matrix(what: &str, rows: &[Vec<f64>], ncols: usize) -> Result<DMatrix<f64>, WbcError> {
    if let Some((i, r)) = rows.iter().enumerate().find(|(_, r)| r.len() != ncols) {
        return Err(WbcError::Dimension {
            what: format!("{what} row {i}"),
            expected: ncols,
            got: r.len(),
        });
    }
    Ok(DMatrix::from_fn(rows.len(), ncols, |i, j| rows[i][j]))
}

/// Writes records as JSON Lines.
pub fn write_recorded(
    out: &mut impl Write,
    records: &[RecordedQp],
    path: &str,
) -> Result<(), WbcError> {
    let io = |e: std::io::Error| WbcError::Io {
        path: path.into(),
        reason: e.to_string(),
    };
    for r in records {
        let p = &r.problem;
        let bound = |v: f64| v.is_finite().then_some(v);
        let rec = Record {
            format: FORMAT_VERSION.into(),
            scenario: r.scenario.clone(),
            tick: r.tick,
            time_s: r.time_s,
            n: p.n(),
            variables: r.variables.clone(),
            h: rows(&p.h),
            g: p.g.iter().copied().collect(),
            a_eq: rows(&p.a_eq),
            b_eq: p.b_eq.iter().copied().collect(),
            c: rows(&p.c),
            c_lower: p.c_lower.iter().map(|&v| bound(v)).collect(),
            c_upper: p.c_upper.iter().map(|&v| bound(v)).collect(),
            solution: Solution {
                solver: r.solver.clone(),
                x: r.x.iter().copied().collect(),
                objective: p.objective(&r.x),
                max_violation: p.max_violation(&r.x),
            },
        };
        let line = serde_json::to_string(&rec).map_err(|e| WbcError::Io {
            path: path.into(),
            reason: e.to_string(),
        })?;
        writeln!(out, "{line}").map_err(io)?;
    }
    Ok(())
}

/// Reads JSON Lines written by [`write_recorded`]; errors name the line and what was wrong.
pub fn read_recorded(input: impl BufRead, path: &str) -> Result<Vec<RecordedQp>, WbcError> {
    let mut out = Vec::new();
    for (ln, line) in input.lines().enumerate() {
        let line = line.map_err(|e| WbcError::Io {
            path: path.into(),
            reason: e.to_string(),
        })?;
        if line.trim().is_empty() {
            continue;
        }
        let what = format!("{path} line {}", ln + 1);
        let bad = |reason: String| WbcError::BadInput {
            what: what.clone(),
            reason,
        };
        let rec: Record = serde_json::from_str(&line).map_err(|e| bad(e.to_string()))?;
        if rec.format != FORMAT_VERSION {
            return Err(bad(format!(
                "format `{}`, expected `{FORMAT_VERSION}`",
                rec.format
            )));
        }
        let n = rec.n;
        let problem = QpProblem {
            h: matrix("H", &rec.h, n)?,
            g: DVector::from_vec(rec.g),
            a_eq: matrix("A_eq", &rec.a_eq, n)?,
            b_eq: DVector::from_vec(rec.b_eq),
            c: matrix("C", &rec.c, n)?,
            c_lower: DVector::from_iterator(
                rec.c_lower.len(),
                rec.c_lower.iter().map(|v| v.unwrap_or(f64::NEG_INFINITY)),
            ),
            c_upper: DVector::from_iterator(
                rec.c_upper.len(),
                rec.c_upper.iter().map(|v| v.unwrap_or(f64::INFINITY)),
            ),
        };
        problem.validate().map_err(|e| bad(e.to_string()))?;
        if rec.solution.x.len() != n {
            return Err(bad(format!(
                "solution has {} values, n = {n}",
                rec.solution.x.len()
            )));
        }
        out.push(RecordedQp {
            scenario: rec.scenario,
            tick: rec.tick,
            time_s: rec.time_s,
            variables: rec.variables,
            problem,
            solver: rec.solution.solver,
            x: DVector::from_vec(rec.solution.x),
        });
    }
    Ok(out)
}

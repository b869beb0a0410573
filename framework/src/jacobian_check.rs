//! Numerical checks of analytic Jacobians, for plug-in authors' tests.
//!
//! [`check_jacobians`] compares every block Jacobian a measurement model returns with
//! central differences of its residual taken through `⊞` on that block, and
//! (optionally) checks that the blocks the model does not list really do not
//! change its residual. [`check_process_jacobian`] does the same for a process
//! model's Φ. On a mismatch the error names the model, block, row, column and
//! both values, so a failing property test says what to fix.

use crate::error::FilterError;
use crate::manifold::Manifold;
use crate::model::{MeasurementModel, ProcessModel, Transition};
use crate::state::{AnyBlockId, State};
use std::fmt;
use thiserror::Error;

/// Step and tolerances of the checks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CheckOptions {
    /// Central-difference step on each tangent coordinate.
    pub step: f64,
    /// An entry passes if `|analytic − numeric| <= abs_tol + rel_tol · max(|analytic|, |numeric|)`.
    pub abs_tol: f64,
    /// Relative tolerance, on the larger magnitude of the two values.
    pub rel_tol: f64,
    /// Also perturb every block the model does not list, and fail if its residual moves.
    pub check_undeclared: bool,
}

impl Default for CheckOptions {
    fn default() -> Self {
        CheckOptions { step: 1e-6, abs_tol: 1e-6, rel_tol: 1e-5, check_undeclared: true }
    }
}

/// Where and how a Jacobian check failed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum JacobianError {
    #[error(
        "model '{model}': d(row {row})/d({block}[{col}]) is {analytic:.9e} analytically but {numeric:.9e} numerically"
    )]
    /// An analytic entry differs from its central difference.
    Mismatch {
        /// The model's name.
        model: String,
        /// The perturbed block; for Φ, `column block -> row block[row in it]`.
        block: String,
        /// Row of the residual; for Φ, of the model's blocks stacked.
        row: usize,
        /// Tangent coordinate of the perturbed block.
        col: usize,
        /// The model's entry, of `H_b` or of Φ.
        analytic: f64,
        /// The central difference it is compared with.
        numeric: f64,
    },
    #[error("model '{model}' does not list block '{block}', but row {row} changes by {numeric:.3e} per unit of {block}[{col}]")]
    /// The residual moves with a block the model does not list (a forgotten Jacobian).
    Undeclared {
        /// The model's name.
        model: String,
        /// The unlisted block.
        block: String,
        /// Row of the residual that moves.
        row: usize,
        /// Tangent coordinate of the perturbed block.
        col: usize,
        /// The central difference `−Δr/2h`, where zero was expected.
        numeric: f64,
    },
    #[error("model '{model}' failed while being checked: {source}")]
    /// The model failed, or returned an invalid linearisation, while being checked.
    Model {
        /// The model's name.
        model: String,
        /// The model's error.
        source: FilterError,
    },
    #[error("model '{model}': {message}")]
    /// A process model wrote Φ of the wrong size.
    Shape {
        /// The model's name.
        model: String,
        /// The size written and the size expected.
        message: String,
    },
}

/// The largest discrepancy found per block, for a passing check.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckReport {
    /// The model's name.
    pub model: String,
    /// (block name, largest |analytic − numeric|) per listed block.
    pub max_error: Vec<(String, f64)>,
}

impl fmt::Display for CheckReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:", self.model)?;
        for (b, e) in &self.max_error {
            write!(f, " {b} {e:.1e}")?;
        }
        Ok(())
    }
}

fn close(a: f64, n: f64, o: &CheckOptions) -> bool {
    (a - n).abs() <= o.abs_tol + o.rel_tol * a.abs().max(n.abs())
}

/// Central difference of `f(state ⊞ δ on block)` along each tangent coordinate.
fn numeric_columns<E>(
    state: &State,
    block: AnyBlockId,
    step: f64,
    f: &dyn Fn(&State) -> Result<Vec<f64>, E>,
) -> Result<Vec<Vec<f64>>, E> {
    let dof = state.dof(block).expect("block exists");
    let mut cols = Vec::with_capacity(dof);
    for j in 0..dof {
        let mut delta = vec![0.0; dof];
        delta[j] = step;
        let mut plus = state.clone();
        plus.boxplus_block(block, &delta).expect("perturbation has the block's DOF");
        delta[j] = -step;
        let mut minus = state.clone();
        minus.boxplus_block(block, &delta).expect("perturbation has the block's DOF");
        let (rp, rm) = (f(&plus)?, f(&minus)?);
        cols.push(rp.iter().zip(&rm).map(|(p, m)| (p - m) / (2.0 * step)).collect());
    }
    Ok(cols)
}

/// Checks every Jacobian of `model` at `state` against central differences.
///
/// ```
/// # use eskf::{check_jacobians, CheckOptions, Filter, JacobianError, Linearization, MeasurementModel, State, BlockId, Result};
/// # use nalgebra::{Matrix1x3, Vector3};
/// /// Range to the origin, with a deliberately wrong Jacobian (2p instead of p/|p|).
/// struct BadRange(BlockId<Vector3<f64>>);
/// impl MeasurementModel for BadRange {
///     fn name(&self) -> &str { "bad range" }
///     fn linearize(&self, s: &State) -> Result<Linearization> {
///         let p = s.get(self.0)?;
///         let mut lin = Linearization::new(1);
///         lin.residual[0] = 1.0 - p.norm();
///         lin.set_jacobian(self.0, 0, &(p.transpose() * 2.0));
///         lin.set_variance(0, 0.01);
///         Ok(lin)
///     }
/// }
/// let mut f = Filter::new();
/// let p = f.add_block("p", Vector3::new(1.0, 2.0, 2.0), &[1.0; 3]).unwrap();
/// let err = check_jacobians(&BadRange(p), f.state(), &CheckOptions::default()).unwrap_err();
/// assert!(matches!(err, JacobianError::Mismatch { row: 0, col: 0, .. }));
/// assert!(err.to_string().contains("d(row 0)/d(p[0])"));
/// ```
pub fn check_jacobians<M: MeasurementModel + ?Sized>(
    model: &M,
    state: &State,
    options: &CheckOptions,
) -> Result<CheckReport, JacobianError> {
    let name = model.name().to_string();
    let as_model_err = |source| JacobianError::Model { model: name.clone(), source };
    let lin = model.linearize(state).map_err(as_model_err)?;
    lin.validate(&name, |b| state.dof(b)).map_err(as_model_err)?;
    let m = lin.rows();
    let residual = |s: &State| -> Result<Vec<f64>, FilterError> {
        let l = model.linearize(s)?;
        if l.rows() != m {
            return Err(FilterError::dim("residual length under perturbation", m, l.rows()));
        }
        Ok(l.residual.iter().copied().collect())
    };
    let mut report = CheckReport { model: name.clone(), max_error: Vec::new() };
    for jac in &lin.jacobians {
        let block = state.name(jac.block).map_err(as_model_err)?.to_string();
        let cols = numeric_columns(state, jac.block, options.step, &residual).map_err(as_model_err)?;
        let mut worst: f64 = 0.0;
        for (c, col) in cols.iter().enumerate() {
            for (r, dr) in col.iter().enumerate() {
                let (analytic, numeric) = (jac.h[(r, c)], -dr);
                if !close(analytic, numeric, options) {
                    return Err(JacobianError::Mismatch { model: name, block, row: r, col: c, analytic, numeric });
                }
                worst = worst.max((analytic - numeric).abs());
            }
        }
        report.max_error.push((block, worst));
    }
    if options.check_undeclared {
        for info in state.blocks() {
            if lin.jacobians.iter().any(|j| j.block == info.id) {
                continue;
            }
            let cols = numeric_columns(state, info.id, options.step, &residual).map_err(as_model_err)?;
            for (c, col) in cols.iter().enumerate() {
                for (r, dr) in col.iter().enumerate() {
                    if !close(0.0, *dr, options) {
                        return Err(JacobianError::Undeclared {
                            model: name,
                            block: info.name,
                            row: r,
                            col: c,
                            numeric: -dr,
                        });
                    }
                }
            }
        }
    }
    Ok(report)
}

/// Checks a process model's Φ at `state` for `input` against central differences of
/// `f(x ⊞ δ) ⊟ f(x)` over the model's blocks.
pub fn check_process_jacobian<P: ProcessModel + ?Sized>(
    model: &P,
    state: &State,
    input: &P::Input,
    options: &CheckOptions,
) -> Result<CheckReport, JacobianError> {
    let name = model.name().to_string();
    let as_model_err = |source| JacobianError::Model { model: name.clone(), source };
    let blocks = model.blocks().to_vec();
    let dofs: Vec<usize> = blocks.iter().map(|b| state.dof(*b)).collect::<Result<_, _>>().map_err(as_model_err)?;
    let k: usize = dofs.iter().sum();
    let mut nominal = state.clone();
    let mut tr = Transition::identity(k);
    model.propagate(&mut nominal, input, &mut tr).map_err(as_model_err)?;
    if tr.phi.nrows() != k || tr.phi.ncols() != k {
        return Err(JacobianError::Shape {
            model: name,
            message: format!("Φ is {} x {}, expected {k} x {k}", tr.phi.nrows(), tr.phi.ncols()),
        });
    }
    // f(s) ⊟ f(x) over the model's blocks, stacked.
    let step_from = |s: &State| -> Result<Vec<f64>, FilterError> {
        let mut out = s.clone();
        let mut scratch = Transition::identity(k);
        model.propagate(&mut out, input, &mut scratch)?;
        let full = out.boxminus(&nominal)?;
        let mut v = Vec::with_capacity(k);
        for &b in &blocks {
            match out.range(b)? {
                Some(r) => v.extend_from_slice(&full[r]),
                None => return Err(FilterError::NotEstimated(out.name(b)?.to_string())),
            }
        }
        Ok(v)
    };
    let mut report = CheckReport { model: name.clone(), max_error: Vec::new() };
    let mut col0 = 0;
    for (&b, &dof) in blocks.iter().zip(&dofs) {
        let block = state.name(b).map_err(as_model_err)?.to_string();
        let cols = numeric_columns(state, b, options.step, &step_from).map_err(as_model_err)?;
        let mut worst: f64 = 0.0;
        for (c, col) in cols.iter().enumerate() {
            for (r, numeric) in col.iter().enumerate() {
                let analytic = tr.phi[(r, col0 + c)];
                if !close(analytic, *numeric, options) {
                    let row_block = row_block_name(state, &blocks, &dofs, r);
                    return Err(JacobianError::Mismatch {
                        model: name,
                        block: format!("{block} -> {row_block}"),
                        row: r,
                        col: c,
                        analytic,
                        numeric: *numeric,
                    });
                }
                worst = worst.max((analytic - numeric).abs());
            }
        }
        report.max_error.push((block, worst));
        col0 += dof;
    }
    Ok(report)
}

fn row_block_name(state: &State, blocks: &[AnyBlockId], dofs: &[usize], row: usize) -> String {
    let mut start = 0;
    for (b, d) in blocks.iter().zip(dofs) {
        if row < start + d {
            return format!("{}[{}]", state.name(*b).unwrap_or("?"), row - start);
        }
        start += d;
    }
    "?".into()
}

/// Which manifold law [`check_manifold_laws`] found broken, with the numbers.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ManifoldLawError {
    /// `(x ⊞ δ) ⊟ x` differs from `δ` in one coordinate.
    #[error("((x ⊞ δ) ⊟ x)[{index}] = {got}, δ[{index}] = {delta}")]
    BoxminusOfBoxplus {
        /// The tangent coordinate.
        index: usize,
        /// `((x ⊞ δ) ⊟ x)[index]`.
        got: f64,
        /// `δ[index]`.
        delta: f64,
    },
    /// `x ⊞ (y ⊟ x)` differs from `y` (with `y = x ⊞ δ`).
    #[error("x ⊞ (y ⊟ x) differs from y by {difference:?}")]
    BoxplusOfBoxminus {
        /// `(x ⊞ (y ⊟ x)) ⊟ y`, every coordinate.
        difference: Vec<f64>,
    },
}

/// Checks `(x ⊞ δ) ⊟ x = δ` and `x ⊞ (y ⊟ x) = y` (with `y = x ⊞ δ`) for a manifold
/// implementation, to a tolerance `tol`. The error says which law failed, with the numbers.
pub fn check_manifold_laws<M: Manifold>(x: &M, delta: &[f64], tol: f64) -> Result<(), ManifoldLawError> {
    let y = x.boxplus(delta);
    let mut back = vec![0.0; M::DOF];
    y.boxminus(x, &mut back);
    for (index, (b, d)) in back.iter().zip(delta).enumerate() {
        if (b - d).abs() > tol {
            return Err(ManifoldLawError::BoxminusOfBoxplus { index, got: *b, delta: *d });
        }
    }
    let z = x.boxplus(&back);
    let mut diff = vec![0.0; M::DOF];
    z.boxminus(&y, &mut diff);
    if diff.iter().any(|v| v.abs() > tol) {
        return Err(ManifoldLawError::BoxplusOfBoxminus { difference: diff });
    }
    Ok(())
}

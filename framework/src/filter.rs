//! The filter: a [`State`] and its [`Covariance`], changed only together.

use crate::covariance::{BlockTransforms, Covariance, CovarianceView, UpdateForm, UpdateScratch};
use crate::error::{FilterError, Result};
use crate::gating::{Gating, UpdateReport};
use crate::held::HeldBlock;
use crate::manifold::Manifold;
use crate::model::{Linearization, MeasurementModel, Noise, ProcessModel, Transition};
use crate::state::{AnyBlockId, BlockId, BlockKind, ErasedBlock, State};
use crate::unobservable::UnobservableDirections;
use faer::Mat;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Filter-wide numerical choices.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FilterOptions {
    /// How the covariance update is computed.
    pub update_form: UpdateForm,
    /// Apply the error-reset Jacobian of each block (SO(3): `I − ½[δθ]×`) after
    /// every update. Off reproduces filters that omit it (most RIO code does).
    pub reset_jacobian: bool,
}

impl Default for FilterOptions {
    fn default() -> Self {
        FilterOptions { update_form: UpdateForm::Standard, reset_jacobian: true }
    }
}

/// An error-state Kalman filter over a registry of typed blocks.
///
/// Every structural change (adding, cloning, augmenting, removing blocks,
/// switching estimation on or off) and every covariance change goes through
/// this type, so the nominal state, the error-state layout and the covariance
/// cannot drift apart.
#[derive(Clone, Debug, Default)]
pub struct Filter {
    state: State,
    cov: Covariance,
    options: FilterOptions,
    scratch: UpdateScratch,
    transition: Option<Transition>,
    propagation: PropagationScratch,
    /// The error reset's transforms of the last update (buffers reused).
    resets: BlockTransforms,
    /// N of the observability-constrained update; `None` (the default) leaves it off.
    unobservable: Option<UnobservableDirections>,
    /// Directions the updates leave alone for now (crate::held).
    pub(crate) held: Vec<HeldBlock>,
}

/// Buffers of [`Filter::propagate`], reused across steps.
#[derive(Clone, Debug)]
struct PropagationScratch {
    /// Per model block: its error-state range, its offset in Φ, its DOF.
    per_block: Vec<(Option<std::ops::Range<usize>>, usize, usize)>,
    /// (error-state index, row in Φ) of the estimated dims, sorted.
    pairs: Vec<(usize, usize)>,
    index: Vec<usize>,
    phi: Mat<f64>,
    q: Mat<f64>,
    /// The model's block values before the step, restored if it fails (boxes reused).
    rollback: Vec<(AnyBlockId, Box<dyn ErasedBlock>)>,
}

impl Default for PropagationScratch {
    fn default() -> Self {
        PropagationScratch {
            per_block: Vec::new(),
            pairs: Vec::new(),
            index: Vec::new(),
            phi: Mat::zeros(0, 0),
            q: Mat::zeros(0, 0),
            rollback: Vec::new(),
        }
    }
}

fn to_faer(m: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

impl Filter {
    /// An empty filter with the default options.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty filter with the given options.
    pub fn with_options(options: FilterOptions) -> Self {
        Filter { options, ..Self::default() }
    }

    /// The filter's numerical options.
    pub fn options(&self) -> &FilterOptions {
        &self.options
    }

    /// Mutable access to the options; a change applies from the next update.
    pub fn options_mut(&mut self) -> &mut FilterOptions {
        &mut self.options
    }

    /// The nominal state: block values and the error-state layout.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Mutable access to nominal values. Layout changes are not possible through it.
    pub fn state_mut(&mut self) -> &mut State {
        &mut self.state
    }

    /// The covariance, read-only, with every deferred propagation applied. It changes only
    /// through the filter's operations, so the state's layout and P cannot drift apart.
    pub fn covariance(&mut self) -> CovarianceView<'_> {
        self.cov.flush();
        CovarianceView::new(&self.cov)
    }

    /// The covariance itself, for the crate's own tooling (proptest strategies).
    #[cfg(feature = "proptest")]
    pub(crate) fn covariance_mut(&mut self) -> &mut Covariance {
        &mut self.cov
    }

    /// Adds an estimated block with independent prior standard deviations `sigmas` (one per DOF).
    pub fn add_block<M: Manifold>(&mut self, name: impl Into<String>, value: M, sigmas: &[f64]) -> Result<BlockId<M>> {
        if sigmas.len() != M::DOF {
            return Err(FilterError::dim("prior sigmas", M::DOF, sigmas.len()));
        }
        let cov = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(M::DOF, sigmas.iter().map(|s| s * s)));
        self.add_block_with_covariance(name, value, &cov)
    }

    /// Adds an estimated block with a full prior covariance (DOF x DOF), uncorrelated with the rest.
    pub fn add_block_with_covariance<M: Manifold>(
        &mut self,
        name: impl Into<String>,
        value: M,
        cov: &DMatrix<f64>,
    ) -> Result<BlockId<M>> {
        let name = name.into();
        if !value.is_valid() {
            return Err(FilterError::NonFinite(format!("initial value of block '{name}'")));
        }
        check_prior(&name, cov, M::DOF)?;
        self.cov.append_independent(to_faer(cov).as_ref())?;
        self.append_zero_unobservable_rows(M::DOF);
        Ok(self.state.insert(name, BlockKind::Fixed, Box::new(value), true).typed())
    }

    /// Adds a block that is not estimated: a fixed parameter with no covariance.
    pub fn add_parameter<M: Manifold>(&mut self, name: impl Into<String>, value: M) -> Result<BlockId<M>> {
        let name = name.into();
        if !value.is_valid() {
            return Err(FilterError::NonFinite(format!("value of parameter '{name}'")));
        }
        Ok(self.state.insert(name, BlockKind::Fixed, Box::new(value), false).typed())
    }

    /// Appends a new estimated block whose error depends linearly on existing blocks
    /// and on measurement noise (e.g. a landmark initialised from a detection):
    ///
    /// `δy = Σ_b J_b δx_b + G n`, `n ~ N(0, R)`, giving `P_yy = J P Jᵀ + G R Gᵀ`, `P_y· = J P_·`.
    ///
    /// `jacobians` lists `(block, J_b)` with `J_b` of size DOF(M) x DOF(b); blocks that are
    /// fixed parameters are ignored. `measurement` is `(G, R)`. With the observability
    /// constraint on, the block's rows of N are `Σ_b J_b N_b`.
    pub fn augment<M: Manifold>(
        &mut self,
        name: impl Into<String>,
        kind: BlockKind,
        value: M,
        jacobians: &[(AnyBlockId, DMatrix<f64>)],
        measurement: Option<(&DMatrix<f64>, &DMatrix<f64>)>,
    ) -> Result<BlockId<M>> {
        let name = name.into();
        if !value.is_valid() {
            return Err(FilterError::NonFinite(format!("initial value of block '{name}'")));
        }
        let d = M::DOF;
        let mut index = Vec::new();
        let mut cols: Vec<(usize, &DMatrix<f64>)> = Vec::new();
        for (i, (b, j)) in jacobians.iter().enumerate() {
            let dof = self.state.dof(*b)?;
            if j.nrows() != d || j.ncols() != dof {
                return Err(FilterError::dim(
                    format!("augmentation Jacobian {i} of '{name}'"),
                    format!("{d} x {dof}"),
                    format!("{} x {}", j.nrows(), j.ncols()),
                ));
            }
            if jacobians[..i].iter().any(|(o, _)| o == b) {
                return Err(FilterError::DuplicateBlock(self.state.name(*b)?.to_string()));
            }
            if let Some(r) = self.state.range(*b)? {
                cols.push((index.len(), j));
                index.extend(r);
            }
        }
        let mut jc = Mat::<f64>::zeros(d, index.len());
        for (start, j) in &cols {
            for c in 0..j.ncols() {
                for r in 0..d {
                    jc[(r, start + c)] = j[(r, c)];
                }
            }
        }
        let noise = match measurement {
            Some((g, r)) => {
                if g.nrows() != d || g.ncols() != r.nrows() || r.nrows() != r.ncols() {
                    return Err(FilterError::dim(
                        format!("noise Jacobian and noise of '{name}'"),
                        format!("{d} x k and k x k"),
                        format!("{} x {} and {} x {}", g.nrows(), g.ncols(), r.nrows(), r.ncols()),
                    ));
                }
                Some(to_faer(&(g * r * g.transpose())))
            }
            None => None,
        };
        self.cov.augment(&index, jc.as_ref(), noise.as_ref().map(|m| m.as_ref()))?;
        if let Some(u) = &mut self.unobservable {
            u.augment(&index, jc.as_ref());
        }
        Ok(self.state.insert(name, kind, Box::new(value), true).typed())
    }

    /// Appends copies of `sources` (stochastic cloning): each copy has the source's value
    /// and exactly its rows and columns of P. Fixed-parameter sources give fixed copies.
    pub fn clone_blocks(&mut self, sources: &[AnyBlockId], names: &[String]) -> Result<Vec<AnyBlockId>> {
        let index = self.clone_index(sources, names)?;
        self.cov.duplicate(&index)?;
        if let Some(u) = &mut self.unobservable {
            u.duplicate(&index);
        }
        self.insert_clones(sources, names)
    }

    /// Appends clones of `sources` taken at a time that the estimated scalar block `offset`
    /// moves (a sensor whose clock is offset by `τ`: the clone is the sources at `t + τ`).
    /// To first order the clone's error is `δc_k = δs_k + ṡ_k δτ`, with `rates[k] = ṡ_k`
    /// the rate of change of source `k` in its tangent space (for a pose: the world
    /// velocity, and the body angular rate under right perturbations):
    ///
    /// `P_cc = J P Jᵀ`, `P_c· = J P_·`, `J = [I | ṡ]` over the sources and `τ`.
    ///
    /// A measurement that uses the clone then carries its sensitivity to `τ` through the
    /// covariance, with no Jacobian of its own. An `offset` that is not estimated gives
    /// exact copies ([`Filter::clone_blocks`]); fixed-parameter sources give fixed copies.
    pub fn clone_blocks_at_offset(
        &mut self,
        sources: &[AnyBlockId],
        names: &[String],
        offset: BlockId<f64>,
        rates: &[DVector<f64>],
    ) -> Result<Vec<AnyBlockId>> {
        let Some(tau) = self.state.range(offset)? else { return self.clone_blocks(sources, names) };
        let index = self.clone_index(sources, names)?;
        if rates.len() != sources.len() {
            return Err(FilterError::dim("clone rates", sources.len(), rates.len()));
        }
        let mut rows = Vec::new();
        for (s, rate) in sources.iter().zip(rates) {
            if self.state.range(*s)?.is_none() {
                continue;
            }
            let dof = self.state.dof(*s)?;
            if rate.len() != dof {
                return Err(FilterError::dim(
                    format!("rate of clone source '{}'", self.state.name(*s)?),
                    dof,
                    rate.len(),
                ));
            }
            if !rate.iter().all(|r| r.is_finite()) {
                return Err(FilterError::NonFinite(format!("rate of clone source '{}'", self.state.name(*s)?)));
            }
            rows.extend(rate.iter().copied());
        }
        let d = index.len();
        let j = Mat::<f64>::from_fn(d, d + 1, |r, c| {
            if c == d {
                rows[r]
            } else if c == r {
                1.0
            } else {
                0.0
            }
        });
        let mut full = index;
        full.push(tau.start);
        self.cov.augment(&full, j.as_ref(), None)?;
        if let Some(u) = &mut self.unobservable {
            u.augment(&full, j.as_ref());
        }
        self.insert_clones(sources, names)
    }

    /// The error-state indices of clone `sources` (estimated ones), checked.
    fn clone_index(&self, sources: &[AnyBlockId], names: &[String]) -> Result<Vec<usize>> {
        if names.len() != sources.len() {
            return Err(FilterError::dim("clone names", sources.len(), names.len()));
        }
        let mut index = Vec::new();
        for (i, s) in sources.iter().enumerate() {
            if sources[..i].contains(s) {
                return Err(FilterError::DuplicateBlock(self.state.name(*s)?.to_string()));
            }
            if let Some(r) = self.state.range(*s)? {
                index.extend(r);
            }
        }
        Ok(index)
    }

    /// Registers the clones of `sources` (their covariance already appended).
    fn insert_clones(&mut self, sources: &[AnyBlockId], names: &[String]) -> Result<Vec<AnyBlockId>> {
        sources
            .iter()
            .zip(names)
            .map(|(s, name)| {
                let value = self.state.erased_value(*s)?;
                let estimated = self.state.is_estimated(*s)?;
                Ok(self.state.insert(name.clone(), BlockKind::Clone, value, estimated))
            })
            .collect()
    }

    /// Removes a block, marginalising it out of the covariance. Every handle to it becomes stale.
    pub fn remove(&mut self, id: impl Into<AnyBlockId>) -> Result<()> {
        let id = id.into();
        if let Some(range) = self.state.range(id)? {
            self.cov.remove(range.clone());
            if let Some(u) = &mut self.unobservable {
                u.remove(range);
            }
        }
        self.state.remove(id)?;
        Ok(())
    }

    /// Adds `noise` (a symmetric positive semi-definite matrix of the block's size) to one
    /// block's covariance, `P_bb += noise`, as process noise on that block alone would: the
    /// cross-covariances are unchanged, so `P` stays positive semi-definite. For recovering
    /// from an event the process model does not know (a collision, a reset), where the
    /// filter would otherwise reject every measurement that tells it so.
    pub fn add_noise(&mut self, id: impl Into<AnyBlockId>, noise: &nalgebra::DMatrix<f64>) -> Result<()> {
        let id = id.into();
        let Some(range) = self.state.range(id)? else {
            return Err(FilterError::model("add_noise", "the block is a fixed parameter: it has no covariance"));
        };
        let n = range.len();
        if noise.nrows() != n || noise.ncols() != n {
            return Err(FilterError::model(
                "add_noise",
                format!("noise is {}x{}, the block has {n} DOF", noise.nrows(), noise.ncols()),
            ));
        }
        let symmetric = (0..n)
            .all(|i| (0..n).all(|j| (noise[(i, j)] - noise[(j, i)]).abs() <= 1e-12 * (1.0 + noise[(i, j)].abs())));
        // (A 1 x 1 noise, a scalar random walk, is checked without the eigensolver's allocation.)
        let psd = match n {
            1 => noise[(0, 0)] >= 0.0,
            _ => noise.clone().symmetric_eigen().eigenvalues.iter().all(|&l| l >= -1e-12),
        };
        if !(noise.iter().all(|x| x.is_finite()) && symmetric && psd) {
            return Err(FilterError::model("add_noise", "noise must be finite, symmetric and positive semi-definite"));
        }
        let q = faer::MatRef::from_column_major_slice(noise.as_slice(), n, n);
        self.cov.add_noise(range, q)
    }

    /// Keeps a block's value but takes it out of the error state (marginalising it):
    /// from now on it is a fixed parameter.
    pub fn stop_estimating(&mut self, id: impl Into<AnyBlockId>) -> Result<()> {
        let range = self.state.stop_estimating(id.into())?;
        self.cov.remove(range.clone());
        if let Some(u) = &mut self.unobservable {
            u.remove(range);
        }
        Ok(())
    }

    /// Makes a fixed parameter estimated again, with a prior uncorrelated with the rest.
    pub fn start_estimating(&mut self, id: impl Into<AnyBlockId>, cov: &DMatrix<f64>) -> Result<()> {
        let id = id.into();
        let dof = self.state.dof(id)?;
        check_prior(self.state.name(id)?, cov, dof)?;
        if self.state.is_estimated(id)? {
            return Err(FilterError::AlreadyEstimated(self.state.name(id)?.to_string()));
        }
        self.cov.append_independent(to_faer(cov).as_ref())?;
        self.append_zero_unobservable_rows(dof);
        self.state.start_estimating(id)?;
        Ok(())
    }

    /// Makes several fixed parameters estimated together with a joint prior `cov`
    /// (over their DOFs, in the order given), e.g. an inertial state whose initial
    /// attitude and accelerometer bias are correlated.
    pub fn start_estimating_jointly(&mut self, ids: &[AnyBlockId], cov: &DMatrix<f64>) -> Result<()> {
        let mut dof = 0;
        for (i, &id) in ids.iter().enumerate() {
            if self.state.is_estimated(id)? {
                return Err(FilterError::AlreadyEstimated(self.state.name(id)?.to_string()));
            }
            if ids[..i].contains(&id) {
                return Err(FilterError::DuplicateBlock(self.state.name(id)?.to_string()));
            }
            dof += self.state.dof(id)?;
        }
        check_prior("joint prior", cov, dof)?;
        self.cov.append_independent(to_faer(cov).as_ref())?;
        self.append_zero_unobservable_rows(dof);
        for &id in ids {
            self.state.start_estimating(id)?;
        }
        Ok(())
    }

    /// One step of a process model: nominal values move, and the covariance of its
    /// blocks is propagated (cross terms deferred, see [`Covariance`]).
    pub fn propagate<P: ProcessModel + ?Sized>(&mut self, model: &P, input: &P::Input) -> Result<()> {
        // Error-state indices of each model block, in the model's order. (An early
        // return drops the scratch; the next step starts a new one.)
        let mut scratch = std::mem::take(&mut self.propagation);
        let PropagationScratch { per_block, pairs, index, phi, q, rollback: trial } = &mut scratch;
        per_block.clear();
        let mut k = 0;
        for &b in model.blocks() {
            let dof = self.state.dof(b)?;
            per_block.push((self.state.range(b)?, k, dof));
            k += dof;
        }
        let mut tr = match self.transition.take() {
            Some(t) if t.phi.nrows() == k => t,
            _ => Transition::identity(k),
        };
        tr.phi.fill_with_identity();
        tr.q.fill(0.0);
        self.state.copy_values_into(model.blocks(), trial)?;
        model.propagate(&mut self.state, input, &mut tr).inspect_err(|_| self.state.restore_values(trial))?;
        let shape_ok = tr.phi.nrows() == k && tr.phi.ncols() == k && tr.q.nrows() == k && tr.q.ncols() == k;
        if !shape_ok {
            self.state.restore_values(trial);
            return Err(FilterError::dim(
                format!("transition of '{}'", model.name()),
                format!("{k} x {k}"),
                format!("{} x {}", tr.phi.nrows(), tr.phi.ncols()),
            ));
        }
        if !self.state.are_valid(model.blocks())? {
            self.state.restore_values(trial);
            return Err(FilterError::NonFinite(format!("state after process model '{}'", model.name())));
        }
        // Sort the estimated dims by error-state index; Φ and Q follow.
        pairs.clear();
        for (range, start, _) in per_block.iter() {
            if let Some(r) = range {
                pairs.extend(r.clone().enumerate().map(|(i, e)| (e, start + i)));
            }
        }
        pairs.sort_unstable();
        index.clear();
        index.extend(pairs.iter().map(|p| p.0));
        // When the model's blocks are all estimated and in error-state order, Φ and Q are
        // used as they are; otherwise the estimated rows and columns are gathered.
        let in_order = pairs.len() == k && pairs.iter().enumerate().all(|(i, p)| p.1 == i);
        if !in_order {
            gather(pairs, &tr, phi, q);
        }
        let (phi, q) = if in_order { (column_major(&tr.phi), column_major(&tr.q)) } else { (phi.as_ref(), q.as_ref()) };
        let propagated = self.cov.propagate(index, phi, q);
        if let (Ok(()), Some(u)) = (&propagated, &mut self.unobservable) {
            u.propagate(index, phi);
        }
        self.transition = Some(tr);
        if let Err(e) = propagated {
            self.state.restore_values(trial);
            return Err(e);
        }
        self.propagation = scratch;
        Ok(())
    }

    /// Linearises `model`, gates it with `model.gating()`, and applies what passed.
    pub fn update<M: MeasurementModel + ?Sized>(&mut self, model: &M) -> Result<UpdateReport> {
        self.update_with(model, model.gating())
    }

    /// As [`update`](Self::update), with the gating given here.
    pub fn update_with<M: MeasurementModel + ?Sized>(&mut self, model: &M, gating: Gating) -> Result<UpdateReport> {
        let lin = model.linearize(&self.state)?;
        self.apply(model.name(), &lin, gating)
    }

    /// Gates and applies a linearisation computed elsewhere.
    pub fn apply(&mut self, name: &str, lin: &Linearization, gating: Gating) -> Result<UpdateReport> {
        gating.validated().map_err(|e| FilterError::model(name, e.to_string()))?;
        lin.validate(name, |b| self.state.dof(b))?;
        let m = lin.rows();
        let mut index = Vec::new();
        let mut hcols: Vec<(usize, usize)> = Vec::new(); // (jacobian, column) per compact column
        for (ji, j) in lin.jacobians.iter().enumerate() {
            if let Some(r) = self.state.range(j.block)? {
                hcols.extend((0..r.len()).map(|c| (ji, c)));
                index.extend(r);
            }
        }
        let mut h = Mat::from_fn(m, index.len(), |r, c| lin.jacobians[hcols[c].0].h[(r, hcols[c].1)]);
        self.project_held(&lin.jacobians, &hcols, &mut h);
        if let Some(u) = &mut self.unobservable {
            if u.dim() != self.state.dim() {
                return Err(FilterError::dim("unobservable directions (rows)", self.state.dim(), u.dim()));
            }
            // The constrained H* gates and updates: no information along N.
            u.constrain(&index, h.as_mut());
        }
        let noise = match &lin.noise {
            Noise::Diagonal(v) => Mat::from_fn(m, m, |i, j| if i == j { v[i] } else { 0.0 }),
            Noise::Full(r) => to_faer(r),
        };
        let out = self.cov.update(
            &index,
            h.as_ref(),
            lin.residual.as_slice(),
            noise.as_ref(),
            &lin.groups,
            gating,
            self.options.update_form,
            &mut self.scratch,
        )?;
        let report = |applied| UpdateReport {
            model: name.to_string(),
            rows: m,
            accepted_rows: out.accepted_rows,
            groups: out.verdicts.clone(),
            applied,
        };
        let Some(dx) = &out.dx else { return Ok(report(false)) };
        self.state.boxplus_all(dx)?;
        if self.options.reset_jacobian {
            let resets = &mut self.resets;
            resets.clear();
            for b in self.state.estimated_blocks() {
                let r = self.state.error_range(b)?;
                let g = resets.push(r.start, r.len());
                if !self.state.reset_jacobian(b, &dx[r.clone()], g)? {
                    resets.pop();
                }
            }
            self.cov.apply_block_transforms(&mut *resets);
            if let Some(u) = &mut self.unobservable {
                u.apply_block_transforms(resets);
            }
        }
        Ok(report(true))
    }

    /// `H P Hᵀ`: the covariance of a linearisation's prediction under the current state
    /// covariance (rows × rows; blocks that are fixed parameters contribute nothing). The
    /// innovation covariance of an update is this plus its noise `R`. Used where a model
    /// needs to know how well the filter already predicts its measurement, e.g. to tell
    /// sensor noise from the filter's own uncertainty in the residuals.
    pub fn prediction_covariance(&mut self, lin: &Linearization) -> Result<DMatrix<f64>> {
        lin.validate("prediction covariance", |b| self.state.dof(b))?;
        let m = lin.rows();
        let mut blocks = Vec::new();
        for j in &lin.jacobians {
            if self.state.range(j.block)?.is_some() {
                blocks.push(j);
            }
        }
        let ids: Vec<AnyBlockId> = blocks.iter().map(|j| j.block).collect();
        let p = self.covariance_of(&ids)?;
        let mut h = DMatrix::zeros(m, p.nrows());
        let mut col = 0;
        for j in &blocks {
            h.view_mut((0, col), (m, j.h.ncols())).copy_from(&j.h);
            col += j.h.ncols();
        }
        let hph = &h * p * h.transpose();
        Ok(0.5 * (&hph + hph.transpose()))
    }

    /// The joint covariance of some blocks (fixed parameters contribute nothing),
    /// in the order given, as a nalgebra matrix.
    pub fn covariance_of(&mut self, blocks: &[AnyBlockId]) -> Result<DMatrix<f64>> {
        let mut index = Vec::new();
        for &b in blocks {
            index.extend(self.state.error_range(b)?);
        }
        let m = self.cov.select(&index, &index);
        Ok(DMatrix::from_fn(index.len(), index.len(), |i, j| m[(i, j)]))
    }

    /// Standard deviations of one block's error.
    pub fn sigmas(&self, id: impl Into<AnyBlockId>) -> Result<Vec<f64>> {
        let r = self.state.error_range(id)?;
        Ok(r.map(|i| self.cov.variance(i).max(0.0).sqrt()).collect())
    }
}

/// The observability-constrained update (docs/framework.md, "Observability-constrained update").
impl Filter {
    /// Switches the observability-constrained update on, with the unobservable
    /// directions N (error-state dim x k) given per block: `(block, rows)` with `rows`
    /// DOF(block) x k; estimated blocks not listed get zero rows. From now on the
    /// filter keeps N in step with every layout change, propagation and error reset,
    /// and every update uses the closest Jacobian `H*` with `H* N = 0`. Replaces any
    /// N given before.
    pub fn set_unobservable_directions(&mut self, rows: &[(AnyBlockId, DMatrix<f64>)]) -> Result<()> {
        let Some((_, first)) = rows.first() else {
            return Err(FilterError::dim("unobservable directions", "rows of at least one block", 0));
        };
        let k = first.ncols();
        if k == 0 {
            return Err(FilterError::dim("unobservable directions", "at least one direction", 0));
        }
        let mut ranges = Vec::with_capacity(rows.len());
        for (i, (b, m)) in rows.iter().enumerate() {
            if rows[..i].iter().any(|(o, _)| o == b) {
                return Err(FilterError::DuplicateBlock(self.state.name(*b)?.to_string()));
            }
            ranges.push(self.checked_rows_range(*b, m, k, "unobservable directions")?);
        }
        let mut u = UnobservableDirections::zeros(self.state.dim(), k);
        for (range, (_, m)) in ranges.into_iter().zip(rows) {
            u.set_rows(range.start, |r, c| m[(r, c)], range.len());
        }
        self.unobservable = Some(u);
        Ok(())
    }

    /// Switches the observability-constrained update off (the default) and forgets N.
    pub fn clear_unobservable_directions(&mut self) {
        self.unobservable = None;
    }

    /// N as the filter keeps it, or `None` while the constraint is off.
    pub fn unobservable_directions(&self) -> Option<&UnobservableDirections> {
        self.unobservable.as_ref()
    }

    /// One estimated block's rows of N (DOF x k).
    pub fn unobservable_rows(&self, id: impl Into<AnyBlockId>) -> Result<DMatrix<f64>> {
        let u = self.unobservable.as_ref().ok_or(FilterError::NoUnobservableDirections)?;
        let rows = u.rows(self.state.error_range(id)?)?;
        Ok(DMatrix::from_fn(rows.nrows(), rows.ncols(), |r, c| rows[(r, c)]))
    }

    /// Overwrites one estimated block's rows of N (DOF x k): for a block added with
    /// [`add_block`](Self::add_block) or [`start_estimating`](Self::start_estimating)
    /// (zero rows) whose value depends on the gauge, e.g. a landmark given in the world
    /// frame, whose rows are `[I, −[l]× g]` for global position and yaw.
    pub fn set_unobservable_rows(&mut self, id: impl Into<AnyBlockId>, rows: &DMatrix<f64>) -> Result<()> {
        let k = self.unobservable.as_ref().ok_or(FilterError::NoUnobservableDirections)?.directions();
        let range = self.checked_rows_range(id.into(), rows, k, "unobservable directions")?;
        let u = self.unobservable.as_mut().expect("checked above");
        u.set_rows(range.start, |r, c| rows[(r, c)], range.len());
        Ok(())
    }

    /// The error-state range of the estimated block `id` after checking that `rows` (the
    /// block's `what`, e.g. its unobservable directions) fits it: DOF x k, finite.
    pub(crate) fn checked_rows_range(
        &self,
        id: AnyBlockId,
        rows: &DMatrix<f64>,
        k: usize,
        what: &str,
    ) -> Result<std::ops::Range<usize>> {
        let range = self.state.error_range(id)?;
        let name = self.state.name(id)?;
        if rows.nrows() != range.len() || rows.ncols() != k {
            return Err(FilterError::dim(
                format!("{what} of '{name}'"),
                format!("{} x {k}", range.len()),
                format!("{} x {}", rows.nrows(), rows.ncols()),
            ));
        }
        if !rows.iter().all(|v| v.is_finite()) {
            return Err(FilterError::NonFinite(format!("{what} of '{name}'")));
        }
        Ok(range)
    }

    /// A new block is independent of the gauge unless told otherwise: zero rows.
    fn append_zero_unobservable_rows(&mut self, d: usize) {
        if let Some(u) = &mut self.unobservable {
            u.append_zeros(d);
        }
    }
}

/// A faer view of a nalgebra matrix (both column-major), without a copy.
fn column_major(m: &DMatrix<f64>) -> faer::MatRef<'_, f64> {
    faer::MatRef::from_column_major_slice(m.as_slice(), m.nrows(), m.ncols())
}

/// Φ and Q of the estimated dims, `pairs` = (error-state index, row in the model's Φ) sorted.
fn gather(pairs: &[(usize, usize)], tr: &Transition, phi: &mut Mat<f64>, q: &mut Mat<f64>) {
    let m = pairs.len();
    if phi.nrows() != m || phi.ncols() != m {
        *phi = Mat::zeros(m, m);
        *q = Mat::zeros(m, m);
    }
    for j in 0..m {
        for i in 0..m {
            phi[(i, j)] = tr.phi[(pairs[i].1, pairs[j].1)];
            q[(i, j)] = tr.q[(pairs[i].1, pairs[j].1)];
        }
    }
}

fn check_prior(name: &str, cov: &DMatrix<f64>, dof: usize) -> Result<()> {
    if cov.nrows() != dof || cov.ncols() != dof {
        return Err(FilterError::dim(
            format!("prior covariance of '{name}'"),
            format!("{dof} x {dof}"),
            format!("{} x {}", cov.nrows(), cov.ncols()),
        ));
    }
    if !cov.iter().all(|v| v.is_finite()) {
        return Err(FilterError::NonFinite(format!("prior covariance of '{name}'")));
    }
    let scale = cov.abs().max().max(1e-300);
    let asymmetric = (cov - cov.transpose()).abs().max() > 1e-12 * scale;
    let negative = dof > 0 && cov.clone().symmetric_eigenvalues().min() < -1e-12 * scale;
    if asymmetric || negative {
        return Err(FilterError::NotPositiveDefinite(format!("prior covariance of '{name}'")));
    }
    Ok(())
}

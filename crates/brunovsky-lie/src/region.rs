//! Regions of state space on which verdicts are sampled.

use std::collections::BTreeMap;

use brunovsky_sym::Symbol;

use crate::LieError;
use crate::numeric::SplitMix64;
use crate::system::ControlAffine;

/// Default number of grid points per axis.
pub const DEFAULT_GRID: usize = 5;
/// Default number of seeded random points.
pub const DEFAULT_RANDOM: usize = 64;
/// Default seed of the random part.
pub const DEFAULT_SEED: u64 = 0x5EED_0001;
/// Cap on the number of grid points (the per-axis count is lowered for large `n`).
pub const MAX_GRID_POINTS: usize = 4096;
/// A grid of 2 points per axis (the box's corners) is used only up to this many points
/// (`n <= 9`); beyond it the corners are replaced by the centre and at least
/// [`CORNERLESS_RANDOM`] random points, so that the sample does not grow as $2^n$.
pub const MAX_CORNER_POINTS: usize = 512;
/// Random points of a sample whose grid collapsed to the centre for lack of room for the corners.
pub const CORNERLESS_RANDOM: usize = 256;
/// Symbolic parameters without a value in [`Region::params`] are drawn
/// uniformly from this interval (seeded), so that sampled checks of formulas
/// with symbolic parameters test a generic, physically signed instance.
pub const PARAM_SAMPLE_RANGE: (f64, f64) = (0.5, 2.0);

/// A box in state space $\prod_i [a_i, b_i]$, sampled on a grid (with
/// `grid_per_axis` points per axis, ends included; one point — the middle —
/// when `grid_per_axis == 1`), at `random_points` seeded uniform random
/// points, and at user `points`.
///
/// Sampled checks need numbers for every parameter: bound parameters of the
/// system use their values, `params` overrides or supplies values, and any
/// symbolic parameter still without a value is drawn from
/// [`PARAM_SAMPLE_RANGE`] with the region's seed (the values used are
/// reported in every sampled verdict).
///
/// # Examples
/// ```
/// use brunovsky_lie::Region;
/// let r = Region::new(vec![(-1.0, 1.0), (0.0, 2.0)]).unwrap().with_grid(3).with_random(0, 1);
/// assert_eq!(r.points().len(), 9);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// One interval `[lower, upper]` per state, in state order.
    pub bounds: Vec<(f64, f64)>,
    /// Grid points per axis (0 = no grid).
    pub grid_per_axis: usize,
    /// Number of seeded uniform random points.
    pub random_points: usize,
    /// Seed of the random points (and of drawn parameter values).
    pub seed: u64,
    /// Extra user points (state order).
    pub points: Vec<Vec<f64>>,
    /// Values for parameters during sampling (override bound values).
    pub params: BTreeMap<Symbol, f64>,
}

impl Region {
    /// A box with the default sampling: a 5-per-axis grid (capped at
    /// [`MAX_GRID_POINTS`]) and 64 random points with [`DEFAULT_SEED`].
    ///
    /// # Errors
    /// [`LieError::InvalidRegion`] for a non-finite bound or `lower > upper`.
    pub fn new(bounds: Vec<(f64, f64)>) -> Result<Self, LieError> {
        for (i, &(lo, hi)) in bounds.iter().enumerate() {
            if !lo.is_finite() || !hi.is_finite() || lo > hi {
                return Err(LieError::InvalidRegion {
                    index: i,
                    state: "?".into(),
                    lower: lo,
                    upper: hi,
                });
            }
        }
        Ok(Self {
            bounds,
            grid_per_axis: DEFAULT_GRID,
            random_points: DEFAULT_RANDOM,
            seed: DEFAULT_SEED,
            points: vec![],
            params: BTreeMap::new(),
        })
    }

    /// The cube $[lo, hi]^n$.
    ///
    /// # Errors
    /// As [`Region::new`].
    pub fn cube(n: usize, lo: f64, hi: f64) -> Result<Self, LieError> {
        Self::new(vec![(lo, hi); n])
    }

    /// Sets the grid points per axis.
    pub fn with_grid(mut self, per_axis: usize) -> Self {
        self.grid_per_axis = per_axis;
        self
    }

    /// Sets the number of random points and their seed.
    pub fn with_random(mut self, count: usize, seed: u64) -> Self {
        self.random_points = count;
        self.seed = seed;
        self
    }

    /// Adds user points.
    pub fn with_points(mut self, points: Vec<Vec<f64>>) -> Self {
        self.points.extend(points);
        self
    }

    /// Gives a parameter a value for sampling.
    pub fn with_param(mut self, name: &str, value: f64) -> Self {
        self.params.insert(Symbol::new(name), value);
        self
    }

    /// Number of states `n` of the box.
    pub fn dim(&self) -> usize {
        self.bounds.len()
    }

    /// The grid points per axis actually used: `grid_per_axis`, lowered (an odd count to the
    /// next odd one, which keeps the centre) so that
    /// the grid has at most [`MAX_GRID_POINTS`] points, and to 1 (the centre) when only
    /// the corners would fit and they are more than [`MAX_CORNER_POINTS`].
    pub fn effective_grid(&self) -> usize {
        let n = self.dim() as u32;
        let mut k = self.grid_per_axis;
        while k > 1 && (k as u128).pow(n) > MAX_GRID_POINTS as u128 {
            // an odd count is lowered to the next odd one, so the grid keeps the box's centre
            // (where singular sets such as x_i = 0 of a symmetric box lie): 5 -> 3 -> 2 -> 1
            k -= if k % 2 == 1 && k > 3 { 2 } else { 1 };
        }
        if k == 2 && 2u128.pow(n) > MAX_CORNER_POINTS as u128 {
            k = 1;
        }
        k
    }

    /// The random points actually drawn: `random_points`, raised to [`CORNERLESS_RANDOM`]
    /// when the grid collapsed to the centre although more points per axis were asked for.
    pub fn effective_random(&self) -> usize {
        if self.grid_per_axis > 1 && self.effective_grid() == 1 && self.dim() > 1 {
            self.random_points.max(CORNERLESS_RANDOM)
        } else {
            self.random_points
        }
    }

    /// The cross-check sample of the box: its seeded random points and user points, without
    /// the grid (same seed, so the same random points and drawn parameter values).
    ///
    /// The grid is what locates singular sets. A sampled pass whose question the exact
    /// analysis has already settled on every point of the box (a rank witness that is a
    /// nonzero number, fields defined everywhere) has no singular set to locate, so it runs on
    /// this sample only, as an independent numeric cross-check of the exact answer. A box
    /// without random or user points returns itself (the pass keeps its grid).
    pub fn cross_check(&self) -> Region {
        if self.random_points == 0 && self.points.is_empty() {
            return self.clone();
        }
        let mut r = self.clone();
        r.grid_per_axis = 0;
        r
    }

    /// The sample of a pass the exact analysis may have settled: `decide` is shown the
    /// [`Region::cross_check`] sample (whose parameter values are the whole sample's: same
    /// seed) and says whether the pass is settled. A settled pass keeps that sample; any other
    /// gets the whole sample (grid, random and user points), built only then.
    pub(crate) fn settled_sample(
        &self,
        states: &[Symbol],
        params: &BTreeMap<Symbol, Option<f64>>,
        decide: impl FnOnce(&Sample) -> crate::Settled,
    ) -> Result<(Sample, crate::Settled), LieError> {
        let cross = self.cross_check().sample_for(states, params)?;
        let settled = decide(&cross);
        if settled.is_settled() {
            Ok((cross, settled))
        } else {
            Ok((self.sample_for(states, params)?, settled))
        }
    }

    /// All sample points: grid, then random, then user points.
    pub fn points(&self) -> Vec<Vec<f64>> {
        let n = self.dim();
        let mut out = vec![];
        let k = self.effective_grid();
        if k > 0 && n > 0 {
            let axis = |i: usize, t: usize| {
                let (lo, hi) = self.bounds[i];
                if k == 1 {
                    0.5 * (lo + hi)
                } else {
                    lo + (hi - lo) * t as f64 / (k - 1) as f64
                }
            };
            let total = k.pow(n as u32);
            for mut idx in 0..total {
                let mut p = vec![0.0; n];
                for (i, pi) in p.iter_mut().enumerate() {
                    *pi = axis(i, idx % k);
                    idx /= k;
                }
                out.push(p);
            }
        }
        let mut rng = SplitMix64::new(self.seed);
        for _ in 0..self.effective_random() {
            out.push(self.bounds.iter().map(|&(lo, hi)| rng.uniform(lo, hi)).collect());
        }
        out.extend(self.points.iter().cloned());
        out
    }

    /// The sample for `sys`: points, checked against the system's dimension,
    /// and a value for every parameter.
    pub(crate) fn sample(&self, sys: &ControlAffine) -> Result<Sample, LieError> {
        self.sample_for(&sys.states, &sys.params)
    }

    pub(crate) fn sample_for(
        &self,
        states: &[Symbol],
        params: &BTreeMap<Symbol, Option<f64>>,
    ) -> Result<Sample, LieError> {
        if self.dim() != states.len() {
            return Err(LieError::Shape {
                what: "region bounds".into(),
                expected: format!("{} intervals (one per state)", states.len()),
                got: self.dim(),
            });
        }
        for (i, (&(lo, hi), s)) in self.bounds.iter().zip(states).enumerate() {
            if !lo.is_finite() || !hi.is_finite() || lo > hi {
                return Err(LieError::InvalidRegion {
                    index: i,
                    state: s.name().to_string(),
                    lower: lo,
                    upper: hi,
                });
            }
        }
        for (j, p) in self.points.iter().enumerate() {
            if p.len() != states.len() {
                return Err(LieError::Shape {
                    what: format!("region point {j}"),
                    expected: format!("{} coordinates", states.len()),
                    got: p.len(),
                });
            }
            if let Some((i, v)) = p.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(LieError::NonFinitePoint {
                    what: format!("region point {j}"),
                    index: i,
                    value: *v,
                });
            }
        }
        for (p, v) in &self.params {
            if !v.is_finite() {
                return Err(LieError::NonFiniteParameter {
                    name: p.name().to_string(),
                    value: *v,
                });
            }
        }
        let mut rng = SplitMix64::new(self.seed ^ 0xA5A5_5A5A_0F0F_F0F0);
        let mut values = BTreeMap::new();
        let mut drawn = vec![];
        for (p, v) in params {
            let val = match (self.params.get(p), v) {
                (Some(x), _) => *x,
                (None, Some(x)) => *x,
                (None, None) => {
                    drawn.push(p.clone());
                    rng.uniform(PARAM_SAMPLE_RANGE.0, PARAM_SAMPLE_RANGE.1)
                }
            };
            values.insert(p.clone(), val);
        }
        Ok(Sample {
            points: self.points(),
            params: values,
            drawn,
            seed: self.seed,
        })
    }
}

/// Points and parameter values of one sampled check.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Sample {
    pub(crate) points: Vec<Vec<f64>>,
    pub(crate) params: BTreeMap<Symbol, f64>,
    pub(crate) drawn: Vec<Symbol>,
    pub(crate) seed: u64,
}

impl Sample {
    /// `e` with the sample's parameter values substituted as exact numbers (short decimals as
    /// rationals, see `num_expr`), for a formula whose value must be decided exactly.
    pub(crate) fn substitute(&self, e: &brunovsky_sym::Expr) -> brunovsky_sym::Expr {
        if self.params.is_empty() {
            return e.clone();
        }
        let values: std::collections::HashMap<Symbol, brunovsky_sym::Expr> = self
            .params
            .iter()
            .map(|(p, v)| (p.clone(), crate::system::num_expr(*v)))
            .collect();
        e.subs(&values)
    }

    pub(crate) fn method(&self) -> crate::Method {
        crate::Method::Sampled {
            points: self.points.len(),
            seed: self.seed,
        }
    }
}

/// The parameter values a sampled verdict used (`drawn` lists those drawn at
/// random because they were symbolic and the region gave no value).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SampledParams {
    /// Every parameter's value during sampling.
    pub values: BTreeMap<Symbol, f64>,
    /// The symbolic parameters whose values were drawn from [`PARAM_SAMPLE_RANGE`].
    pub drawn: Vec<Symbol>,
}

impl From<&Sample> for SampledParams {
    fn from(s: &Sample) -> Self {
        Self {
            values: s.params.clone(),
            drawn: s.drawn.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_includes_ends_and_is_capped() {
        let r = Region::cube(2, -1.0, 1.0).unwrap().with_grid(3).with_random(0, 0);
        let p = r.points();
        assert_eq!(p.len(), 9);
        assert!(p.contains(&vec![-1.0, 1.0]));
        assert!(p.contains(&vec![0.0, 0.0]));
        let big = Region::cube(8, 0.0, 1.0).unwrap();
        assert!(big.effective_grid().pow(8) <= MAX_GRID_POINTS);
    }

    #[test]
    fn a_lowered_odd_grid_keeps_the_centre() {
        // 5^6 points are too many: 3 per axis (centre kept), not 4 (centre missed)
        let r = Region::cube(6, -2.0, 2.0).unwrap();
        assert_eq!(r.effective_grid(), 3);
        assert!(r.points().contains(&vec![0.0; 6]));
        // an even request goes down one at a time; 5 points per axis fit up to n = 5
        assert_eq!(
            Region::cube(6, -2.0, 2.0).unwrap().with_grid(4).effective_grid(),
            4
        );
        assert_eq!(Region::cube(5, -2.0, 2.0).unwrap().effective_grid(), 5);
        assert_eq!(
            Region::cube(7, -2.0, 2.0).unwrap().with_grid(9).effective_grid(),
            3
        );
    }

    #[test]
    fn random_points_are_seeded_and_inside() {
        let r = Region::new(vec![(0.0, 1.0), (5.0, 6.0)])
            .unwrap()
            .with_grid(0)
            .with_random(20, 3);
        let a = r.points();
        assert_eq!(a, r.points());
        assert!(
            a.iter()
                .all(|p| (0.0..=1.0).contains(&p[0]) && (5.0..=6.0).contains(&p[1]))
        );
    }

    #[test]
    fn bad_bounds_are_rejected() {
        assert!(matches!(
            Region::new(vec![(1.0, 0.0)]),
            Err(LieError::InvalidRegion { .. })
        ));
        assert!(Region::new(vec![(f64::NAN, 0.0)]).is_err());
    }
}

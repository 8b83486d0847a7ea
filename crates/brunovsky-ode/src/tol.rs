//! Tolerances: scalar or per component.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OVector, SVector};

use crate::OdeError;

/// A relative or absolute tolerance: one value for all components, or one
/// per component (length must equal the state dimension).
#[derive(Debug, Clone, PartialEq)]
pub enum Tolerance {
    /// The same tolerance for every component.
    Scalar(f64),
    /// One tolerance per component.
    PerComponent(Vec<f64>),
}

impl From<f64> for Tolerance {
    fn from(v: f64) -> Self {
        Tolerance::Scalar(v)
    }
}

impl From<Vec<f64>> for Tolerance {
    fn from(v: Vec<f64>) -> Self {
        Tolerance::PerComponent(v)
    }
}

impl<const N: usize> From<SVector<f64, N>> for Tolerance {
    fn from(v: SVector<f64, N>) -> Self {
        Tolerance::PerComponent(v.iter().copied().collect())
    }
}

impl Tolerance {
    /// Validate (finite, > 0, right length) and expand to a vector.
    pub(crate) fn to_vector<D: Dim>(&self, name: &'static str, dim: D) -> Result<OVector<f64, D>, OdeError>
    where
        DefaultAllocator: Allocator<D>,
    {
        let n = dim.value();
        let check = |index: usize, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(value)
            } else {
                Err(OdeError::InvalidTolerance { name, index, value })
            }
        };
        match self {
            Tolerance::Scalar(v) => Ok(OVector::from_element_generic(
                dim,
                nalgebra::Const::<1>,
                check(0, *v)?,
            )),
            Tolerance::PerComponent(v) => {
                if v.len() != n {
                    return Err(OdeError::ToleranceLength {
                        name,
                        len: v.len(),
                        n,
                    });
                }
                let mut out = OVector::zeros_generic(dim, nalgebra::Const::<1>);
                for (i, &x) in v.iter().enumerate() {
                    out[i] = check(i, x)?;
                }
                Ok(out)
            }
        }
    }
}

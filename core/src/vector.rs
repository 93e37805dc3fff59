//! Vectors in any dimension from one source: `Vector<D>` is nalgebra's stack vector.

/// A `D`-dimensional vector of `f64`.
pub type Vector<const D: usize> = nalgebra::SVector<f64, D>;

/// Builds a vector from a slice of at least `D` components (extra components ignored).
pub fn from_slice<const D: usize>(values: &[f64]) -> Vector<D> {
    Vector::<D>::from_fn(|i, _| values.get(i).copied().unwrap_or(0.0))
}

//! The distance matrix type: path lengths between nodes, square, row-major. Its own module so
//! the searches that fill it ([`super::matrix`], [`super::room_graph`]) do not import each other.

use super::TourError;

/// A square matrix of path lengths in metres; `f64::INFINITY` = no path.
#[derive(Debug, Clone, PartialEq)]
pub struct DistanceMatrix {
    size: usize,
    values: Vec<f64>,
}

impl DistanceMatrix {
    /// A matrix from `size × size` values in row-major order. Values must be non-negative
    /// (`f64::INFINITY` allowed); the diagonal is set to 0.
    pub fn new(size: usize, mut values: Vec<f64>) -> Result<Self, TourError> {
        if size.checked_mul(size) != Some(values.len()) {
            return Err(TourError::MatrixSize {
                size,
                got: values.len(),
            });
        }
        if let Some(i) = values.iter().position(|v| v.is_nan() || *v < 0.0) {
            return Err(TourError::MatrixValue {
                row: i / size,
                col: i % size,
                value: values[i],
            });
        }
        for i in 0..size {
            values[i * size + i] = 0.0;
        }
        Ok(Self { size, values })
    }

    /// A matrix with entry (i, j) = `f(i, j)` (the diagonal is 0).
    pub fn from_fn(size: usize, f: impl Fn(usize, usize) -> f64) -> Result<Self, TourError> {
        let values = (0..size * size).map(|k| f(k / size, k % size)).collect();
        Self::new(size, values)
    }

    /// Number of nodes.
    pub fn size(&self) -> usize {
        self.size
    }

    /// Length from node `i` to node `j`.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.values[i * self.size + j]
    }

    /// The rows, e.g. for JSON.
    pub fn rows(&self) -> Vec<Vec<f64>> {
        self.values
            .chunks(self.size.max(1))
            .map(<[f64]>::to_vec)
            .collect()
    }

    /// The matrix of the nodes `keep` (in that order).
    pub fn select(&self, keep: &[usize]) -> DistanceMatrix {
        let size = keep.len();
        let values = (0..size * size)
            .map(|k| self.get(keep[k / size], keep[k % size]))
            .collect();
        DistanceMatrix { size, values }
    }

    /// Length of the closed tour 0 → `order`… → 0 (`order` without node 0).
    pub fn tour_length(&self, order: &[usize]) -> f64 {
        let mut len = 0.0;
        let mut at = 0;
        for &n in order {
            len += self.get(at, n);
            at = n;
        }
        len + self.get(at, 0)
    }
}

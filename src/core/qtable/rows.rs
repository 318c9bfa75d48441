//! A row of action values and the reductions the learners take of one.

use rand::Rng;

/// One row of action values, by value (a prior row is computed, not stored).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    pub(super) values: [f64; 8],
    pub(super) len: usize,
}

impl std::ops::Deref for Row {
    type Target = [f64];
    #[inline]
    fn deref(&self) -> &[f64] {
        &self.values[..self.len]
    }
}

impl std::ops::DerefMut for Row {
    #[inline]
    fn deref_mut(&mut self) -> &mut [f64] {
        &mut self.values[..self.len]
    }
}

/// A stored Q-value type (`f32` in zero tables, `f64` with a prior).
pub trait Value: Copy + PartialOrd {
    /// Below every value.
    const NEG_INFINITY: Self;
}

impl Value for f32 {
    const NEG_INFINITY: Self = f32::NEG_INFINITY;
}

impl Value for f64 {
    const NEG_INFINITY: Self = f64::NEG_INFINITY;
}

/// The largest value of `row` (`-inf` for an empty row). Values are never NaN.
#[inline]
pub fn row_max<T: Value>(row: &[T]) -> T {
    row.iter()
        .copied()
        .fold(T::NEG_INFINITY, |m, x| if x > m { x } else { m })
}

/// The index of the largest value of `row`, the lowest among exact ties.
#[inline]
pub fn argmax_first<T: Value>(row: &[T]) -> usize {
    let mut best = 0;
    for (a, v) in row.iter().enumerate().skip(1) {
        if *v > row[best] {
            best = a;
        }
    }
    best
}

/// The index of the largest value of `row`, exact ties broken uniformly at random (the RNG is
/// drawn only when there is a tie).
#[inline]
pub fn argmax_random<T: Value>(row: &[T], rng: &mut impl Rng) -> usize {
    let best = row_max(row);
    let ties = row.iter().filter(|v| **v == best).count();
    let mut pick = if ties > 1 {
        rng.random_range(0..ties)
    } else {
        0
    };
    for (a, v) in row.iter().enumerate() {
        if *v == best {
            if pick == 0 {
                return a;
            }
            pick -= 1;
        }
    }
    0
}

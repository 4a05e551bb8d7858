//! A dense LU decomposition with partial pivoting of a small `N × N` matrix, sized at compile
//! time and kept on the stack, as a type: the factors and the pivots travel together.
//!
//! For the project's systems (`N ≤ 12`; 3 states on the rig, 7 in the quarter car) a library
//! LU (nalgebra, faer) costs more in dispatch and allocation than the factorisation itself
//! (`n³/3 ≈ 100` flops for `n = 7`); with `N` a constant the small loops unroll.

// Index loops mirror the formulas of the substitutions.
#![allow(clippy::needless_range_loop)]

use thiserror::Error;

/// The matrix has no LU decomposition with partial pivoting: in column `column` every
/// candidate pivot is zero or not finite.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error("singular matrix: no finite nonzero pivot in column {column}")]
pub struct SingularMatrix {
    /// The column (0-based) without a usable pivot.
    pub column: usize,
}

/// `P A = L U` of an `N × N` matrix `A`, with partial pivoting (`perm[k]`: the row of `A` that
/// ends in row `k`); `L` (unit diagonal) below and `U` on and above the diagonal of `lu`, the
/// diagonal of `U` stored inverted, so that the solves multiply instead of divide (the back
/// substitution is a serial chain: a division's latency per row). The permutation is kept
/// whole, so a solve gathers `b` once instead of a chain of dependent swaps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DenseLu<const N: usize> {
    lu: [[f64; N]; N],
    perm: [usize; N],
}

impl<const N: usize> DenseLu<N> {
    /// The decomposition of the identity matrix (`L = U = I`, no row swaps).
    pub fn identity() -> Self {
        Self {
            lu: std::array::from_fn(|i| std::array::from_fn(|j| f64::from(u8::from(i == j)))),
            perm: std::array::from_fn(|k| k),
        }
    }

    /// Factorises `a` (row-major, `a[i][j]` the entry in row `i`, column `j`); an error if a
    /// pivot is zero or not finite (a singular matrix, or NaN/infinite entries).
    pub fn factor(a: [[f64; N]; N]) -> Result<Self, SingularMatrix> {
        let mut lu = Self {
            lu: a,
            perm: std::array::from_fn(|k| k),
        };
        lu.factor_in_place()?;
        Ok(lu)
    }

    /// Factorises the iteration matrix `W = c I − J` of `jac` (row-major) into `self`, as
    /// [`DenseLu::factor`] of that matrix does (the same operations, the same bits), without
    /// building `W` apart and moving it: the Rosenbrock methods' `c = 1/(hγ)`. On an error
    /// `self` holds no usable factors.
    pub fn factor_shifted(&mut self, jac: &[[f64; N]; N], c: f64) -> Result<(), SingularMatrix> {
        for i in 0..N {
            for j in 0..N {
                self.lu[i][j] = -jac[i][j];
            }
            self.lu[i][i] += c;
        }
        self.perm = std::array::from_fn(|k| k);
        self.factor_in_place()
    }

    /// The factorisation of `self.lu` in place, `self.perm` the identity on entry.
    fn factor_in_place(&mut self) -> Result<(), SingularMatrix> {
        let (a, perm) = (&mut self.lu, &mut self.perm);
        for k in 0..N {
            let mut p = k;
            let mut best = a[k][k].abs();
            for (i, row) in a.iter().enumerate().skip(k + 1) {
                if row[k].abs() > best {
                    best = row[k].abs();
                    p = i;
                }
            }
            if !(best > 0.0 && best.is_finite()) {
                return Err(SingularMatrix { column: k });
            }
            perm.swap(k, p);
            a.swap(k, p);
            let pivot = a[k];
            let inv = 1.0 / pivot[k];
            a[k][k] = inv;
            for row in a.iter_mut().skip(k + 1) {
                let l = row[k] * inv;
                row[k] = l;
                for j in k + 1..N {
                    row[j] -= l * pivot[j];
                }
            }
        }
        Ok(())
    }

    /// Solves `A x = b` in place: `b` becomes `x`.
    pub fn solve(&self, b: &mut [f64; N]) {
        let lu = &self.lu;
        let unpermuted = *b;
        for k in 0..N {
            b[k] = unpermuted[self.perm[k]];
        }
        for i in 1..N {
            let mut s = b[i];
            for j in 0..i {
                s -= lu[i][j] * b[j];
            }
            b[i] = s;
        }
        // the back substitution sums each row from its last column down, so that the
        // unknown found last (`b[i + 1]`) enters last: the terms of the unknowns found before
        // it are summed while it is computed, and the chain from one row to the next is one
        // product, one difference and the scaling (summed the other way, each row waited for
        // `b[i + 1]` before its first term: a chain of `N − i` dependent operations per row)
        for i in (0..N).rev() {
            let mut s = b[i];
            for j in (i + 1..N).rev() {
                s -= lu[i][j] * b[j];
            }
            b[i] = s * lu[i][i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solves_a_system_that_needs_pivoting() {
        // a zero in the top-left corner forces a row swap
        let a = [[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]];
        let x = [1.0, -2.0, 3.0];
        let mut b: [f64; 3] = std::array::from_fn(|i| (0..3).map(|j| a[i][j] * x[j]).sum());
        DenseLu::factor(a).unwrap().solve(&mut b);
        for i in 0..3 {
            assert!((b[i] - x[i]).abs() < 1e-14, "{b:?}");
        }
    }

    #[test]
    fn lu_reports_a_singular_matrix() {
        let e = DenseLu::factor([[1.0, 2.0], [2.0, 4.0]]).unwrap_err();
        assert_eq!(e, SingularMatrix { column: 1 });
        let e = DenseLu::factor([[f64::NAN, 0.0], [0.0, 1.0]]).unwrap_err();
        assert_eq!(e.column, 0);
    }

    #[test]
    fn the_shifted_factorisation_is_that_of_the_shifted_matrix_bit_for_bit() {
        // a Jacobian whose pivots move rows (large entries off the diagonal)
        let jac = [
            [0.0, 1.0, 0.0, 0.0],
            [-70.0, -3.0, 70.0, 3.0e4],
            [0.0, 0.0, 0.0, 1.0],
            [1.5e10, -2.0e3, -1.5e10, -8.0e7],
        ];
        let c = 1.0 / (1e-4 * 0.25);
        let w = std::array::from_fn(|i| {
            std::array::from_fn(|j| -jac[i][j] + if i == j { c } else { 0.0 })
        });
        let direct = DenseLu::<4>::factor(w).unwrap();
        let mut shifted = DenseLu::identity();
        shifted.factor_shifted(&jac, c).unwrap();
        assert_eq!(shifted, direct);
        // and it solves W x = b
        let x = [1.0, -2.0, 0.5, 3.0];
        let mut b: [f64; 4] = std::array::from_fn(|i| (0..4).map(|j| w[i][j] * x[j]).sum());
        shifted.solve(&mut b);
        for i in 0..4 {
            assert!((b[i] - x[i]).abs() < 1e-9 * x[i].abs().max(1.0), "{b:?}");
        }
    }

    #[test]
    fn the_identity_solves_to_itself_exactly() {
        let mut b = [1.5, -2.25, 1e-300, 7.0];
        let id = std::array::from_fn(|i| std::array::from_fn(|j| f64::from(u8::from(i == j))));
        let lu = DenseLu::<4>::factor(id).unwrap();
        assert_eq!(lu, DenseLu::identity());
        lu.solve(&mut b);
        assert_eq!(b, [1.5, -2.25, 1e-300, 7.0]);
    }
}

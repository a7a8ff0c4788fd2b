//! Relative displacements of an N-segment crawler (eqs. 13–15): `u_n = u(X_n)`,
//! `ε = J u` with `J = (1/L)·(I − shift)`.

/// `u_n = L Σ_{j ≤ n} ε_j` for `n = 1..N` (eq. 14 at `X = X_n`); `u_0 = 0` is implied.
pub fn relative_displacements(strains: &[f64], length: f64) -> Vec<f64> {
    let mut acc = 0.0;
    strains
        .iter()
        .map(|e| {
            acc += length * e;
            acc
        })
        .collect()
}

/// `ε = J u`, i.e. `ε_n = (u_n − u_{n−1}) / L` with `u_0 = 0` (eq. 15).
pub fn strains_from_displacements(u: &[f64], length: f64) -> Vec<f64> {
    let mut prev = 0.0;
    u.iter()
        .map(|&x| {
            let e = (x - prev) / length;
            prev = x;
            e
        })
        .collect()
}

/// The matrix `J` of eq. (15) as a dense row-major `N×N` array: `1/L` on the diagonal, `−1/L`
/// on the subdiagonal.
pub fn j_matrix(n: usize, length: f64) -> Vec<Vec<f64>> {
    (0..n)
        .map(|i| {
            let mut row = vec![0.0; n];
            row[i] = 1.0 / length;
            if i > 0 {
                row[i - 1] = -1.0 / length;
            }
            row
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn j_inverts_the_cumulative_sum() {
        let eps = [0.1, -0.2, 0.05, 0.3];
        let l = 0.7;
        let u = relative_displacements(&eps, l);
        let back = strains_from_displacements(&u, l);
        for (a, b) in eps.iter().zip(&back) {
            assert!((a - b).abs() < 1e-15);
        }
        let j = j_matrix(4, l);
        for (i, row) in j.iter().enumerate() {
            let ju: f64 = row.iter().zip(&u).map(|(a, b)| a * b).sum();
            assert!((ju - eps[i]).abs() < 1e-15);
        }
    }
}

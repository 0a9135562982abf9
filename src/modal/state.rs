//! The first-order state matrix shared by every complex eigen-decomposition of a mass-scaled
//! second-order system (the exact plant, the modal sum, the driven modes).

/// The first-order state matrix of a mass-scaled second-order system,
/// [[0, s·I], [−K̃/s, −C̃]] for the state [s·M^½ x; M^½ ẋ] (K̃ = M^-½ K M^-½, C̃ likewise, given
/// entry by entry as `kt(i, j)`, `ct(i, j)`; `s` a frequency scale, 1/s, that balances the two
/// blocks). The one form behind the exact plant's, the modal sum's and the driven modes'
/// complex eigen-decompositions.
pub fn scaled_state_matrix(
    n: usize,
    s: f64,
    kt: impl Fn(usize, usize) -> f64,
    ct: impl Fn(usize, usize) -> f64,
) -> faer::Mat<f64> {
    faer::Mat::<f64>::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => 0.0,
        (true, false) => {
            if j - n == i {
                s
            } else {
                0.0
            }
        }
        (false, true) => -kt(i - n, j) / s,
        (false, false) => -ct(i - n, j - n),
    })
}

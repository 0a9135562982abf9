//! Dense decompositions with the same bits on every CPU: the real nonsymmetric eigenproblem
//! ([`eigen`]), the symmetric one ([`symmetric_eigen`]) and complex LU with partial pivoting
//! ([`ComplexLu`]), for the lumped models' (and the reduced hybrid's) small dense matrices.
//!
//! # Contract
//! Plain scalar `f64` arithmetic (`+ − × ÷` and `sqrt`, each correctly rounded by IEEE 754) in
//! an order fixed by the code alone: no `mul_add` or other fused multiply-add, no SIMD dispatch
//! at run time, no parallelism, no platform transcendentals (`hypot`, `exp`, `sin`, …: the
//! 2-norms and plane rotations here scale by the largest magnitude and take `sqrt` of a sum of
//! squares, [`hypot`]). Rust never contracts `a * b + c` into an FMA, and the compiler may only
//! vectorize element-wise loops (whose lanes compute exactly what the scalar loop does), never
//! reorder a sum. So the same input gives the same bits on x86-64 with or without AVX2/AVX-512
//! and on aarch64. faer is used for storage only (`faer::Mat` and `faer::c64` indexing at the
//! boundary); the work happens on column-major `Vec<f64>`s, by contiguous columns.
//!
//! # Conventions
//! - [`eigen`]: eigenvalues in the order of the diagonal of the real Schur form, top to bottom; a
//!   complex pair takes two consecutive places, Im λ > 0 first, and the two values are exact
//!   conjugates, as are their vectors. Each eigenvector has unit 2-norm (its phase is what the
//!   back-substitution gives). faer 0.24's `Mat::eigen` follows the same rule on its own Schur
//!   form (so its order can differ from ours where the deflations differ) but leaves the vectors
//!   unnormalized (Z·x with x's diagonal entry 1 in the Schur basis, so ‖v‖ ≥ 1). No call site
//!   depends on the order (each sorts or pairs by value) or on the scale of a vector.
//!   [`Eigen::sigma_min_bound`] flags a defective matrix, whose vectors come out parallel.
//! - [`symmetric_eigen`]: reads the lower triangle; eigenvalues ascending, vectors orthonormal,
//!   each with its largest-magnitude entry (the first of equals) positive.
//! - [`ComplexLu`]: P A = L U with the pivot of largest |Re| + |Im| in its column (the first of
//!   equals); an exactly zero pivot is an error.
//!
//! # What stays on faer
//! The FE table's sparse eigensolver and reduction (`fe::*`), and modal identification
//! (`modal::ident::*`, `study::update`: least-squares and companion-matrix eigenproblems of
//! measured data). Their results are compared at tolerance, not to the bit: they either feed
//! only the hybrid's reduced basis, whose modes are checked by their residuals, or they fit
//! noisy measured data where the last bits carry no meaning. faer's `eigen` stays the
//! independent twin of [`eigen`] in the tests (`tests/linalg.rs`), and [`crate::modal::jacobi`]
//! that of [`symmetric_eigen`].

pub mod eig;
pub mod kernels;
pub mod lu;
pub mod symmetric;

pub use eig::{Eigen, eigen};
pub use kernels::{LinalgError, hypot};
pub use lu::ComplexLu;
pub use symmetric::{SymmetricEigen, symmetric_eigen};

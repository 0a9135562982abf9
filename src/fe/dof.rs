//! The nodal degrees of freedom of the shell mesh.

/// Number of DOFs per node (u, v, w, θx, θy, θz).
pub const DOF_PER_NODE: usize = 6;

/// Names of the six nodal DOF components, in order.
pub const COMPONENTS: [&str; 6] = ["u", "v", "w", "rx", "ry", "rz"];

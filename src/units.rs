//! Units at the boundary (placeholder; filled by the foundation work).

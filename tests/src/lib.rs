//! Cross-crate integration tests of the cell.

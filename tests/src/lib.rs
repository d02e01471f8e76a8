//! Cross-crate integration tests of the cell live in `tests/tests/`; the python-can host tests in
//! `tests/python/`. This library is empty.

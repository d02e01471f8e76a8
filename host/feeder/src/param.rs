//! Range checks of numerical parameters, shared by every module that takes them.

/// A numerical parameter outside its valid range (or NaN).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("parameter {name} = {value} is out of range ({expected})")]
pub struct ParamError {
    /// Parameter name.
    pub name: &'static str,
    /// Its value.
    pub value: f64,
    /// The valid range.
    pub expected: &'static str,
}

/// `Ok` when `value` is finite and `ok` holds, else the [`ParamError`] naming it.
pub fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), ParamError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(ParamError {
            name,
            value,
            expected,
        })
    }
}

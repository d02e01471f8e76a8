//! Physics models of the cell for the simulator, in SI units, stepped with an explicit time step.

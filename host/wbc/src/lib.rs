//! Whole-body QP control of the humanoid: rigid-body dynamics, tasks, QP solver, balance monitor, scenarios.

//! The arms: kinematics with analytic IK ([`kinematics`]), timed joint moves ([`trajectory`]) and the
//! cell layout ([`cell`]).

pub mod cell;
pub mod kinematics;
pub mod trajectory;

pub use cell::{ArmMount, CellLayout, Station, StationKind};
pub use kinematics::{ArmParams, Joints};
pub use trajectory::JointMove;

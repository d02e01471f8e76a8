//! Regrasp planning: the graph ([`graph`]) and its search with the robustness rule and lazy
//! re-validation ([`search`]).

pub mod graph;
pub mod search;

pub use graph::{GraphError, GraphParams, PartModel, RegraspGraph, StateKind};
pub use search::{Plan, PlanNode, SearchError, SearchOptions, StepKind};

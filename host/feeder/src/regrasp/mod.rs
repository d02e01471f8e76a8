//! Regrasp planning: the graph ([`graph`]), its search with the robustness rule and lazy
//! re-validation ([`search`]), and the per-graph summary that proves "no plan" without a search
//! ([`feasibility`]).

pub mod feasibility;
pub mod graph;
pub mod search;

pub use graph::{GraphError, GraphParams, PartModel, RegraspGraph, StateKind};
pub use search::{Plan, PlanNode, SearchError, SearchOptions, StepKind};

//! Errors as the command line reports them: a code, a message and an exit status.

use crate::core::grid::GridError;
use crate::core::planner::PlanError;
use crate::io::LoadError;
use crate::settings::SettingsError;

/// A failed command.
#[derive(Debug, Clone, PartialEq)]
pub struct CliError {
    /// Stable machine-readable code (also in the JSON output).
    pub code: &'static str,
    /// What went wrong, for a person.
    pub message: String,
    /// Process exit status.
    pub exit_status: i32,
}

impl CliError {
    /// An error with the given code, message and exit status.
    pub fn new(code: &'static str, message: impl Into<String>, exit_status: i32) -> Self {
        CliError {
            code,
            message: message.into(),
            exit_status,
        }
    }

    /// A malformed flag value.
    pub fn usage(message: impl Into<String>) -> Self {
        CliError::new("invalid_arguments", message, 2)
    }
}

impl From<LoadError> for CliError {
    fn from(e: LoadError) -> Self {
        CliError::new("map_load_failed", e.to_string(), 3)
    }
}

impl From<GridError> for CliError {
    fn from(e: GridError) -> Self {
        CliError::new("invalid_map", e.to_string(), 3)
    }
}

impl From<SettingsError> for CliError {
    fn from(e: SettingsError) -> Self {
        CliError::new("invalid_parameters", e.to_string(), 4)
    }
}

impl From<PlanError> for CliError {
    fn from(e: PlanError) -> Self {
        let exit_status = match e {
            PlanError::InvalidParameters(_) => 4,
            PlanError::StartOutsideMap(_) | PlanError::GoalOutsideMap(_) => 5,
            PlanError::StartOccupied(_) | PlanError::GoalOccupied(_) => 6,
            PlanError::GoalUnreachable { .. } => 7,
            PlanError::NoPathWithinBudget { .. } => 8,
        };
        CliError::new(e.code(), e.to_string(), exit_status)
    }
}

//! Scenario files: what to simulate, kept apart from the aircraft (as JSBSim keeps scripts
//! apart from aircraft definitions).

use super::schedule::InputSignalSpec;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A scenario file.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// Integration settings.
    #[serde(default)]
    pub simulation: SimulationSpec,
    /// Environment (wind).
    #[serde(default)]
    pub environment: EnvironmentSpec,
    /// Input signals added to the initial (or trimmed) inputs.
    #[serde(default)]
    pub inputs: Vec<InputSignalSpec>,
}

/// Integration settings of a scenario; command-line flags override them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// Duration. Default 10 s.
    #[serde(default = "d_duration")]
    pub duration_s: f64,
    /// Step (and output interval). Default 0.001 s.
    #[serde(default = "d_dt")]
    pub dt_s: f64,
    /// Integrator name. Default `rk4`.
    #[serde(default = "d_solver")]
    pub solver: String,
    /// Log every N-th step. Default 1.
    #[serde(default = "d_every")]
    pub log_every: usize,
}

fn d_duration() -> f64 {
    10.0
}
fn d_dt() -> f64 {
    0.001
}
fn d_solver() -> String {
    "rk4".into()
}
fn d_every() -> usize {
    1
}

impl Default for SimulationSpec {
    fn default() -> Self {
        Self {
            duration_s: d_duration(),
            dt_s: d_dt(),
            solver: d_solver(),
            log_every: d_every(),
        }
    }
}

/// Constant environment.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentSpec {
    /// Wind (velocity of the air mass) in NED. Default calm.
    #[serde(default)]
    pub wind_n_m_s: [f64; 3],
}

/// The JSON Schema of scenario files.
pub fn json_schema() -> serde_json::Value {
    serde_json::to_value(schemars::schema_for!(ScenarioSpec)).unwrap_or(serde_json::Value::Null)
}

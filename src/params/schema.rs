//! The typed schema of a parameter file. Unknown keys are errors, so a typo
//! (`inertai = ...`) never silently falls back to a default.

use serde::{Deserialize, Deserializer, Serialize};

/// A plane vector `[x, y]`: exactly two numbers (a fixed-size array alone
/// would take the first two of `[x, y, z]` and ignore the rest).
fn point<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    match v[..] {
        [x, y] => Ok([x, y]),
        _ => Err(serde::de::Error::custom(format!(
            "expected a plane vector [x, y] of 2 numbers, found {} number(s)",
            v.len()
        ))),
    }
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// One parameter file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamsFile {
    /// A short human-readable name of the vehicle or variant.
    #[serde(default)]
    pub name: Option<String>,
    /// Free text: where the numbers come from.
    #[serde(default)]
    pub description: Option<String>,
    /// `[[link]]`: link 0 is the base, then links 1..N in chain order.
    #[serde(rename = "link")]
    pub links: Vec<LinkSpec>,
    /// `[[joint]]`: joint k (1-based) joins link k−1 and link k.
    #[serde(rename = "joint", default)]
    pub joints: Vec<JointSpec>,
    /// `[[extra_body]]`: rigid bodies always fixed to a link (payloads,
    /// ballast weights).
    #[serde(rename = "extra_body", default)]
    pub extra_bodies: Vec<BodySpec>,
    /// `[[brace]]`: rigid bodies fixed to a link only when an experiment asks
    /// for them by name (the 1-DOF brace).
    #[serde(rename = "brace", default)]
    pub braces: Vec<BodySpec>,
    /// The IMU (gyro + accelerometer), on link 0.
    pub imu: ImuSpec,
    /// `[[puck]]`: air-bearing puck contact points.
    #[serde(rename = "puck", default)]
    pub pucks: Vec<PointSpec>,
    /// `[[thruster]]`: cold-gas thrusters on link 0.
    #[serde(rename = "thruster", default)]
    pub thrusters: Vec<ThrusterSpec>,
}

/// A link of the chain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    /// Optional name, for reports.
    #[serde(default)]
    pub name: Option<String>,
    /// Mass m_k (kg).
    pub mass: f64,
    /// Moment of inertia I_zz about the link's own CM (kg m²).
    pub inertia: f64,
    /// CM in the link's own frame (m).
    #[serde(deserialize_with = "point")]
    pub cm: [f64; 2],
    /// The next joint (for the last link: its end point) in the link's own
    /// frame (m).
    #[serde(deserialize_with = "point")]
    pub next: [f64; 2],
    /// How well the file knows this link's parameters ([`super::prior`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<super::prior::Uncertainty>,
}

/// A revolute joint and its drive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    /// The joint's zero (rad, default 0): at a recorded q_k = 0, link k's
    /// frame is rotated by `zero` (counter-clockwise about +z) from link
    /// k−1's. The conventions' vehicle has 0 (link k parallel to link k−1
    /// at q_k = 0); SPOT's shoulder has π/2. An extension of the
    /// conventions' frames: link k's absolute angle is θ + Σ (q_i + zero_i).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub zero: f64,
    /// Link-side torque constant k_τ (N m/A), gearbox included.
    pub torque_constant: f64,
    /// Motor controller current limit (A).
    pub current_limit: f64,
    /// Motor stall current at full supply voltage (A). With `no_load_speed`
    /// it defines the DC motor's voltage limit: the current available in the
    /// direction of motion falls linearly from the stall current at rest to
    /// zero at the no-load speed. Only the simulator needs it.
    #[serde(default)]
    pub stall_current: Option<f64>,
    /// Link-side no-load speed at full supply voltage (rad/s).
    #[serde(default)]
    pub no_load_speed: Option<f64>,
}

/// A rigid body fixed to a link: a brace or an extra body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// Name (required for braces, which experiments refer to by name).
    #[serde(default)]
    pub name: Option<String>,
    /// The link it is fixed to (0 = base).
    pub link: usize,
    /// Mass (kg).
    pub mass: f64,
    /// I_zz about its own CM (kg m²).
    pub inertia: f64,
    /// Its CM in the frame of `link` (m).
    #[serde(deserialize_with = "point")]
    pub cm: [f64; 2],
}

/// The IMU mounting.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImuSpec {
    /// Position of the IMU's sensing point in link 0 (m).
    #[serde(deserialize_with = "point")]
    pub at: [f64; 2],
}

/// A point fixed to a link.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointSpec {
    /// Optional name.
    #[serde(default)]
    pub name: Option<String>,
    /// The link that carries it.
    pub link: usize,
    /// Position in that link's frame (m).
    #[serde(deserialize_with = "point")]
    pub at: [f64; 2],
}

/// A thruster fixed to link 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThrusterSpec {
    /// Thruster number as in thesis table 3.6 (1..8).
    pub id: u32,
    /// Nozzle position in link 0 (m).
    #[serde(deserialize_with = "point")]
    pub at: [f64; 2],
    /// Direction of the force on the vehicle, in link 0 (normalised on use).
    #[serde(deserialize_with = "point")]
    pub direction: [f64; 2],
    /// Force when on (N).
    pub force: f64,
}

impl ParamsFile {
    /// Deserialize from a parsed table, naming the key path on error.
    pub(crate) fn deserialize_table(table: toml::Table) -> Result<ParamsFile, String> {
        let text = toml::to_string(&table).map_err(|e| e.to_string())?;
        // Re-parse as a document so that serde errors carry a key path and a
        // position; a table built from a file we just read prints back
        // identically in structure, and the key path is what users act on.
        toml::from_str::<ParamsFile>(&text).map_err(|e| strip_position(&e.to_string(), &text))
    }
}

/// toml's messages quote the offending line of the text they parsed. That
/// text is our re-serialisation, not the user's file, so keep the message and
/// key but drop the line/column that would point into the wrong text.
fn strip_position(msg: &str, _text: &str) -> String {
    let mut out = Vec::new();
    for line in msg.lines() {
        let t = line.trim_start();
        if t.starts_with("TOML parse error at line")
            || t.starts_with('|')
            || t.chars().all(|c| c.is_ascii_digit() || c == ' ' || c == '|')
        {
            continue;
        }
        out.push(line.trim());
    }
    out.join(" ").trim().to_string()
}

//! Any tensegrity's topology as data (a robot file's `[structure]`, issue 23): its bars (node
//! pairs with length, radius and density), its cables (node pairs with stiffness, damping and
//! rest length), its actuators (tendons of their own, each driven by one motor signal) and,
//! optionally, its node coordinates; checked here with the field named, so a bad file is
//! refused before anything is built. `hull.rs` finds its faces, `form_finding.rs` its
//! prestressed equilibrium when no coordinates are given.
//!
//! Conventions, as the six-bar's (`crate::topology`): every node is the end of exactly one bar
//! (a class-1 tensegrity), so `n` bars have nodes `0..2n`; a cable's length and rate are
//! reservoir channels, in cable order; an actuator is not a cable (the six-bar's two are
//! tendons beside its 24 cables).
//!
//! `live.rs` simulates any structure ([`StructureRobot`]); the six-bar's own `crate::Robot`
//! keeps its fixed-size state, whose snapshot bytes stored runs depend on.

pub mod form_finding;
pub mod hull;
pub mod live;

pub use live::{StructureRobot, StructureRobotError};

use serde::{Deserialize, Serialize};

/// Most bars a structure may have (a 32-bar structure has 64 nodes and, with 4 cables a node,
/// 128 reservoir channels; the literature's robots have 3 to 12).
pub const MAX_BARS: usize = 32;
/// Most cables a structure may have.
pub const MAX_CABLES: usize = 256;
/// Most actuators (motor signals) a structure may have.
pub const MAX_ACTUATORS: usize = 8;
/// Fewest cables at a node: a bar end held by fewer can move freely (a mechanism).
pub const MIN_CABLES_PER_NODE: usize = 3;
/// Longest bar or cable rest length, and farthest coordinate, m: a robot, not a bridge (and
/// far from where the geometry's squares overflow).
pub const MAX_LENGTH: f64 = 1000.0;

/// A tensegrity's members (module docs). Each member's omitted values take the robot file's
/// `[bars]`, `[passive]` and `[actuators]` values ([`MemberDefaults`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StructureSpec {
    /// Node coordinates, m, one per node (`2 * bars.len()`); none: found by form-finding.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nodes: Option<Vec<[f64; 3]>>,
    /// The rigid bars.
    pub bars: Vec<BarMember>,
    /// The passive cables, in reservoir order.
    pub cables: Vec<CableMember>,
    /// The actuated tendons, in motor-signal order.
    #[serde(default)]
    pub actuators: Vec<ActuatorMember>,
}

/// One bar.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BarMember {
    /// Its two end nodes.
    pub nodes: [usize; 2],
    /// Length between its end nodes, m (default `bars.length`, or the nodes' distance).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    /// Capsule radius, m (default `bars.radius`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Density, kg/m^3 (default `bars.density`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density: Option<f64>,
}

/// One passive cable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CableMember {
    /// The two nodes it joins.
    pub nodes: [usize; 2],
    /// Stiffness, N/m (default `passive.stiffness`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    /// Damping, kg/s (default `passive.damping`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<f64>,
    /// Rest length, m (default `passive.rest_length`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rest_length: Option<f64>,
}

/// One actuated tendon; its rest length is `L * u(t)`, `L` its length at the passive
/// equilibrium.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorMember {
    /// The two nodes it joins.
    pub nodes: [usize; 2],
    /// Stiffness, N/m (default `actuators.stiffness`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    /// Damping, kg/s (default `actuators.damping`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<f64>,
}

/// The values a member takes when it gives none (a robot file's sections).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MemberDefaults {
    /// `bars.length`, m.
    pub bar_length: f64,
    /// `bars.radius`, m.
    pub bar_radius: f64,
    /// `bars.density`, kg/m^3.
    pub bar_density: f64,
    /// `passive.stiffness`, N/m.
    pub cable_stiffness: f64,
    /// `passive.damping`, kg/s.
    pub cable_damping: f64,
    /// `passive.rest_length`, m.
    pub cable_rest_length: f64,
    /// `actuators.stiffness`, N/m.
    pub actuator_stiffness: f64,
    /// `actuators.damping`, kg/s.
    pub actuator_damping: f64,
}

impl MemberDefaults {
    /// A robot spec's sections.
    pub fn of(spec: &crate::RobotSpec) -> Self {
        MemberDefaults {
            bar_length: spec.bars.length,
            bar_radius: spec.bars.radius,
            bar_density: spec.bars.density,
            cable_stiffness: spec.passive.stiffness,
            cable_damping: spec.passive.damping,
            cable_rest_length: spec.passive.rest_length,
            actuator_stiffness: spec.actuators.stiffness,
            actuator_damping: spec.actuators.damping,
        }
    }
}

/// A structure that cannot be built, with the dotted field it is about
/// (`structure.cables[3].nodes`).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("invalid robot spec: `{field}` {reason}")]
pub struct StructureError {
    /// The field, e.g. `structure.bars[2].length`.
    pub field: String,
    /// What is wrong with it.
    pub reason: String,
}

fn invalid<T>(field: impl Into<String>, reason: impl Into<String>) -> Result<T, StructureError> {
    Err(StructureError {
        field: field.into(),
        reason: reason.into(),
    })
}

fn positive(field: String, v: f64) -> Result<(), StructureError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        invalid(field, format!("must be a finite number > 0, got {v}"))
    }
}

/// A length: finite, > 0 and at most [`MAX_LENGTH`].
fn length(field: String, v: f64) -> Result<(), StructureError> {
    positive(field.clone(), v)?;
    if v > MAX_LENGTH {
        return invalid(field, format!("must be at most {MAX_LENGTH} m, got {v}"));
    }
    Ok(())
}

fn non_negative(field: String, v: f64) -> Result<(), StructureError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        invalid(field, format!("must be a finite number >= 0, got {v}"))
    }
}

/// A member's value, or its default.
fn or(value: Option<f64>, default: f64) -> f64 {
    value.unwrap_or(default)
}

impl StructureSpec {
    /// The paper's six-bar (`crate::topology`: its 6 bars and 24 cables) as data, with the
    /// actuators at `actuators` (a robot file's `actuators.nodes`), every value the defaults.
    pub fn six_bar(actuators: [[usize; 2]; 2]) -> StructureSpec {
        StructureSpec {
            nodes: None,
            bars: (0..crate::topology::BAR_COUNT)
                .map(|b| BarMember {
                    nodes: [2 * b, 2 * b + 1],
                    length: None,
                    radius: None,
                    density: None,
                })
                .collect(),
            cables: crate::topology::CABLES
                .iter()
                .map(|&nodes| CableMember {
                    nodes,
                    stiffness: None,
                    damping: None,
                    rest_length: None,
                })
                .collect(),
            actuators: actuators
                .iter()
                .map(|&nodes| ActuatorMember {
                    nodes,
                    stiffness: None,
                    damping: None,
                })
                .collect(),
        }
    }

    /// Number of nodes: two per bar.
    pub fn node_count(&self) -> usize {
        2 * self.bars.len()
    }

    /// Each bar's length: its own, or its nodes' distance when coordinates are given, or the
    /// default.
    pub fn bar_lengths(&self, defaults: &MemberDefaults) -> Vec<f64> {
        self.bars
            .iter()
            .map(|b| match (b.length, &self.nodes) {
                (Some(l), _) => l,
                (None, Some(nodes)) => distance(nodes[b.nodes[0]], nodes[b.nodes[1]]),
                (None, None) => defaults.bar_length,
            })
            .collect()
    }

    /// Checks every member (module docs); the first problem found, with its field.
    pub fn validate(&self, defaults: &MemberDefaults) -> Result<(), StructureError> {
        let bars = self.bars.len();
        if bars < 3 {
            return invalid(
                "structure.bars",
                format!("has {bars} bars: a tensegrity in space needs at least 3"),
            );
        }
        if bars > MAX_BARS {
            return invalid(
                "structure.bars",
                format!("has {bars} bars: at most {MAX_BARS} are supported"),
            );
        }
        let nodes = self.node_count();
        let mut owner: Vec<Option<usize>> = vec![None; nodes];
        for (b, bar) in self.bars.iter().enumerate() {
            let field = format!("structure.bars[{b}].nodes");
            let [i, j] = bar.nodes;
            for n in [i, j] {
                if n >= nodes {
                    return invalid(
                        field,
                        format!(
                            "names node {n}, but {bars} bars have nodes 0..{nodes} (each node ends one bar)"
                        ),
                    );
                }
            }
            if i == j {
                return invalid(field, format!("joins node {i} to itself"));
            }
            for n in [i, j] {
                if let Some(other) = owner[n] {
                    return invalid(
                        field,
                        format!("names node {n}, already an end of structure.bars[{other}]"),
                    );
                }
                owner[n] = Some(b);
            }
        }
        if let Some(coordinates) = &self.nodes {
            if coordinates.len() != nodes {
                return invalid(
                    "structure.nodes",
                    format!(
                        "has {} coordinates for {nodes} nodes (two a bar)",
                        coordinates.len()
                    ),
                );
            }
            for (n, p) in coordinates.iter().enumerate() {
                if !p.iter().all(|v| v.is_finite() && v.abs() <= MAX_LENGTH) {
                    return invalid(
                        format!("structure.nodes[{n}]"),
                        format!(
                            "must be finite and within {MAX_LENGTH} m of the origin, got [{}, {}, {}]",
                            p[0], p[1], p[2]
                        ),
                    );
                }
                if let Some(m) = (0..n).find(|&m| distance(coordinates[m], *p) < 1e-9) {
                    return invalid(
                        format!("structure.nodes[{n}]"),
                        format!("is at the same place as structure.nodes[{m}]"),
                    );
                }
            }
        }
        let lengths = self.bar_lengths(defaults);
        for (b, (bar, &bar_length)) in self.bars.iter().zip(&lengths).enumerate() {
            let field = |name: &str| format!("structure.bars[{b}].{name}");
            length(field("length"), bar_length)?;
            if let (Some(l), Some(coordinates)) = (bar.length, &self.nodes) {
                let d = distance(coordinates[bar.nodes[0]], coordinates[bar.nodes[1]]);
                if (l - d).abs() > 1e-6 * l.max(1.0) {
                    return invalid(
                        field("length"),
                        format!("is {l} m, but its nodes are {d} m apart"),
                    );
                }
            }
            let radius = or(bar.radius, defaults.bar_radius);
            positive(field("radius"), radius)?;
            if 2.0 * radius >= bar_length {
                return invalid(
                    field("radius"),
                    format!(
                        "must be less than half of the bar's length {bar_length} m, got {radius}"
                    ),
                );
            }
            positive(field("density"), or(bar.density, defaults.bar_density))?;
        }
        if self.cables.is_empty() {
            return invalid("structure.cables", "is empty: a tensegrity needs cables");
        }
        if self.cables.len() > MAX_CABLES {
            return invalid(
                "structure.cables",
                format!(
                    "has {} cables: at most {MAX_CABLES} are supported",
                    self.cables.len()
                ),
            );
        }
        let mut per_node = vec![0usize; nodes];
        let mut tendons: Vec<([usize; 2], String)> = Vec::new();
        let mut check_tendon = |field: String,
                                [i, j]: [usize; 2],
                                what: &str|
         -> Result<(), StructureError> {
            for n in [i, j] {
                if n >= nodes {
                    return invalid(
                        field,
                        format!("names node {n}, but the structure has nodes 0..{nodes}"),
                    );
                }
            }
            if i == j {
                return invalid(field, format!("joins node {i} to itself"));
            }
            if owner[i] == owner[j] {
                let b = owner[i].expect("every node ends a bar");
                return invalid(
                    field,
                    format!(
                        "joins nodes {i} and {j}, the ends of structure.bars[{b}]: {what} cannot run along a bar"
                    ),
                );
            }
            let key = [i.min(j), i.max(j)];
            if let Some((_, first)) = tendons.iter().find(|(k, _)| *k == key) {
                return invalid(
                    field,
                    format!("joins nodes {i} and {j}, as {first} already does"),
                );
            }
            tendons.push((key, field.trim_end_matches(".nodes").to_string()));
            Ok(())
        };
        for (c, cable) in self.cables.iter().enumerate() {
            let field = |name: &str| format!("structure.cables[{c}].{name}");
            check_tendon(field("nodes"), cable.nodes, "a cable")?;
            for n in cable.nodes {
                per_node[n] += 1;
            }
            non_negative(
                field("stiffness"),
                or(cable.stiffness, defaults.cable_stiffness),
            )?;
            non_negative(field("damping"), or(cable.damping, defaults.cable_damping))?;
            length(
                field("rest_length"),
                or(cable.rest_length, defaults.cable_rest_length),
            )?;
        }
        if self.actuators.is_empty() {
            return invalid(
                "structure.actuators",
                "is empty: the robot needs at least one actuator to be driven",
            );
        }
        if self.actuators.len() > MAX_ACTUATORS {
            return invalid(
                "structure.actuators",
                format!(
                    "has {} actuators: at most {MAX_ACTUATORS} are supported",
                    self.actuators.len()
                ),
            );
        }
        for (a, actuator) in self.actuators.iter().enumerate() {
            let field = |name: &str| format!("structure.actuators[{a}].{name}");
            check_tendon(field("nodes"), actuator.nodes, "an actuator")?;
            non_negative(
                field("stiffness"),
                or(actuator.stiffness, defaults.actuator_stiffness),
            )?;
            non_negative(
                field("damping"),
                or(actuator.damping, defaults.actuator_damping),
            )?;
        }
        if let Some(n) = (0..nodes).find(|&n| per_node[n] < MIN_CABLES_PER_NODE) {
            return invalid(
                "structure.cables",
                format!(
                    "hold node {n} with {} cables: a bar end needs at least {MIN_CABLES_PER_NODE}, or it moves freely (a mechanism)",
                    per_node[n]
                ),
            );
        }
        Ok(())
    }
}

/// A robot file that cannot be read: its robot sections or its `[structure]`.
#[derive(Debug, thiserror::Error)]
pub enum RobotFileError {
    /// The robot sections (`[bars]`, `[passive]`, ...).
    #[error(transparent)]
    Spec(#[from] crate::SpecError),
    /// The `[structure]` table.
    #[error(transparent)]
    Structure(#[from] StructureError),
}

/// Reads a robot file that may have a `[structure]` (module docs): its robot spec (the
/// defaults of its members) and its structure, both checked. A file without one reads
/// exactly as `RobotSpec::from_toml_str` reads it.
pub fn parse_robot_file(
    text: &str,
) -> Result<(crate::RobotSpec, Option<StructureSpec>), RobotFileError> {
    let mut table: toml::Table = text.parse().map_err(crate::SpecError::Parse)?;
    let Some(structure) = table.remove("structure") else {
        return Ok((crate::RobotSpec::from_toml_str(text)?, None));
    };
    let spec: crate::RobotSpec = toml::Value::Table(table)
        .try_into()
        .map_err(crate::SpecError::Parse)?;
    spec.validate()?;
    let structure: StructureSpec =
        structure
            .try_into()
            .map_err(|e: toml::de::Error| StructureError {
                field: "structure".into(),
                reason: e.message().trim_end().to_string(),
            })?;
    structure.validate(&MemberDefaults::of(&spec))?;
    Ok((spec, Some(structure)))
}

/// Whether a robot file's text has a `[structure]` table.
pub fn has_structure(text: &str) -> bool {
    text.parse::<toml::Table>()
        .is_ok_and(|t| t.contains_key("structure"))
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    crate::relaxation::norm(crate::relaxation::sub(a, b))
}

#[cfg(test)]
mod tests;

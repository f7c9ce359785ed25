//! The raw TOML form of a spec, as serde reads it: every value with its
//! byte span, nothing checked yet (the passes of [`super::check`] do that).

use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;

pub(super) type S<T> = Spanned<T>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSpec {
    pub(super) model: S<RawModel>,
    pub(super) base: S<RawBase>,
    #[serde(default)]
    pub(super) segment: Vec<S<RawSegment>>,
    #[serde(default)]
    pub(super) contact: Vec<S<RawContact>>,
    #[serde(default)]
    pub(super) reference: Vec<S<RawReference>>,
    #[serde(default)]
    pub(super) landing: Option<S<RawLanding>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLanding {
    pub(super) torso: S<String>,
    pub(super) arms: S<String>,
    pub(super) thigh: S<String>,
    pub(super) shank: S<String>,
    pub(super) foot: S<String>,
    /// Segment name → the role it is locked to.
    #[serde(default)]
    pub(super) locked: BTreeMap<String, S<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawModel {
    pub(super) name: S<String>,
    #[serde(default)]
    pub(super) title: Option<S<String>>,
    pub(super) source: S<String>,
    pub(super) gravity: S<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawBase {
    pub(super) name: S<String>,
    pub(super) x: S<String>,
    pub(super) y: S<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSegment {
    pub(super) name: S<String>,
    pub(super) parent: S<String>,
    #[serde(default)]
    pub(super) attach: Option<S<String>>,
    pub(super) direction: S<String>,
    pub(super) angle: S<String>,
    #[serde(default)]
    pub(super) mass: Option<S<String>>,
    pub(super) length: S<String>,
    #[serde(default)]
    pub(super) com: Option<S<String>>,
    #[serde(default)]
    pub(super) inertia: Option<S<String>>,
    #[serde(default)]
    pub(super) part: Vec<S<RawPart>>,
    #[serde(default)]
    pub(super) limits: Option<S<RawLimits>>,
    #[serde(default)]
    pub(super) joint: Option<S<RawJoint>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPart {
    pub(super) name: S<String>,
    pub(super) mass: S<String>,
    pub(super) com: S<String>,
    pub(super) inertia: S<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLimits {
    pub(super) min: S<String>,
    pub(super) max: S<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawJoint {
    pub(super) name: S<String>,
    pub(super) moment: S<String>,
    #[serde(default)]
    pub(super) angle: Option<S<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawContact {
    #[serde(default)]
    pub(super) name: Option<S<String>>,
    #[serde(default)]
    pub(super) load: Option<S<bool>>,
    pub(super) segment: S<String>,
    pub(super) at: S<String>,
    #[serde(default)]
    pub(super) force_x: Option<S<String>>,
    #[serde(default)]
    pub(super) force_y: Option<S<String>>,
    #[serde(default)]
    pub(super) moment: Option<S<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawReference {
    pub(super) name: S<String>,
    pub(super) segment: S<String>,
    pub(super) value: S<String>,
    #[serde(default)]
    pub(super) note: Option<S<String>>,
}

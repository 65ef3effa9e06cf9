//! Spec-shaped serde structs of a `.esp` file, field for field as Google Earth Studio writes it.

use serde::{Deserialize, Serialize};

/// The top level of a `.esp` file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RawProject {
    /// Format version (16 to 18 seen).
    pub model_version: u32,
    /// Name, frame rate, size and duration.
    pub settings: RawSettings,
    /// Scenes; atoll writes and reads one.
    pub scenes: Vec<RawScene>,
    /// The playback range.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub playback_manager: Option<RawPlayback>,
}

/// `settings`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RawSettings {
    /// Project name (rendered frames are named after it).
    #[serde(default)]
    pub name: String,
    /// Frames per second.
    pub frame_rate: f64,
    /// Render size.
    pub dimensions: RawDimensions,
    /// Duration in frames (D renders D + 1 images).
    pub duration: f64,
    /// `"frames"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_format: Option<String>,
}

/// `settings.dimensions`, pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RawDimensions {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
}

/// One scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RawScene {
    /// Interpolation model flags, kept as raw JSON.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub animation_model: Option<serde_json::Value>,
    /// Duration in frames.
    pub duration: f64,
    /// The attribute tree.
    pub attributes: Vec<RawAttribute>,
    /// Export flags, kept as raw JSON.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera_export: Option<serde_json::Value>,
}

/// A node of the attribute tree: a group (with `attributes`) or a leaf (with `value` and
/// `keyframes`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RawAttribute {
    /// Attribute name, e.g. `cameraGroup`, `longitude`.
    #[serde(rename = "type")]
    pub kind: String,
    /// The static value of a leaf.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<RawValue>,
    /// Keyframes of a leaf.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub keyframes: Option<Vec<RawKeyframe>>,
    /// Whether it shows in the timeline.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub in_timeline: Option<bool>,
    /// Children of a group.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attributes: Option<Vec<RawAttribute>>,
}

/// A leaf's value: normalised, with an optional explicit range.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RawValue {
    /// Physical value at `relative = 1`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_value_range: Option<f64>,
    /// Physical value at `relative = 0`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_value_range: Option<f64>,
    /// The normalised value; absent = Google Earth Studio's default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relative: Option<f64>,
    /// A logarithmic scale (atoll reads linear scales only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub logarithmic: Option<bool>,
}

/// A keyframe: normalised time and value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RawKeyframe {
    /// Fraction of the scene duration, [0, 1].
    pub time: f64,
    /// Normalised value, [0, 1].
    pub value: f64,
    /// Easing into the keyframe.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transition_in: Option<RawTransition>,
    /// Easing out of the keyframe.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transition_out: Option<RawTransition>,
}

/// Keyframe easing: `linear` or `auto` (bezier) with a tangent handle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RawTransition {
    /// Handle x.
    #[serde(default)]
    pub x: f64,
    /// Handle y.
    #[serde(default)]
    pub y: f64,
    /// Handle weight (bezier only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub influence: Option<f64>,
    /// `linear` or `auto`.
    #[serde(rename = "type")]
    pub kind: String,
}

/// `playbackManager`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RawPlayback {
    /// The played frame range.
    pub range: RawRange,
}

/// `playbackManager.range`, frames.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RawRange {
    /// First frame.
    pub start: f64,
    /// Last frame (inclusive).
    pub end: f64,
}

//! `visualization_msgs` (the Kilted/Jazzy definitions, with textures and mesh files).

use super::builtin_interfaces::Duration;
use super::geometry_msgs::{Point, Pose, Vector3};
use super::sensor_msgs::CompressedImage;
use super::std_msgs::{ColorRGBA, Header};
use serde::{Deserialize, Serialize};

/// `visualization_msgs/msg/UVCoordinate`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UVCoordinate {
    /// u.
    pub u: f32,
    /// v.
    pub v: f32,
}

/// `visualization_msgs/msg/MeshFile`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MeshFile {
    /// File name.
    pub filename: String,
    /// File contents.
    pub data: Vec<u8>,
}

/// `visualization_msgs/msg/Marker`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Marker {
    /// Frame and time.
    pub header: Header,
    /// Namespace.
    pub ns: String,
    /// Id within the namespace.
    pub id: i32,
    /// Shape (`CUBE_LIST`, `LINE_LIST`, ...).
    #[serde(rename = "type")]
    pub marker_type: i32,
    /// `ADD`, `DELETE`, `DELETEALL`.
    pub action: i32,
    /// Pose.
    pub pose: Pose,
    /// Scale.
    pub scale: Vector3,
    /// Colour when `colors` is empty.
    pub color: ColorRGBA,
    /// How long the marker lasts (0: forever).
    pub lifetime: Duration,
    /// Whether it follows its frame.
    pub frame_locked: bool,
    /// Points of list markers.
    pub points: Vec<Point>,
    /// Per-point colours.
    pub colors: Vec<ColorRGBA>,
    /// Texture URI.
    pub texture_resource: String,
    /// Texture.
    pub texture: CompressedImage,
    /// Texture coordinates.
    pub uv_coordinates: Vec<UVCoordinate>,
    /// Text.
    pub text: String,
    /// Mesh URI.
    pub mesh_resource: String,
    /// Mesh file.
    pub mesh_file: MeshFile,
    /// Whether to use the mesh's materials.
    pub mesh_use_embedded_materials: bool,
}

impl Marker {
    /// `type` value of a list of cubes.
    pub const CUBE_LIST: i32 = 6;
    /// `type` value of a list of line segments.
    pub const LINE_LIST: i32 = 5;
    /// `action` value that adds or replaces.
    pub const ADD: i32 = 0;
}

/// `visualization_msgs/msg/MarkerArray`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MarkerArray {
    /// The markers.
    pub markers: Vec<Marker>,
}

super::messages!(MarkerArray);

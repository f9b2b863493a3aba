//! What a scene load, a device or a render tells the user it did differently from what was asked: a kind that
//! a program can act on (`--strict` fails on any), and the message a person reads.

use serde::Serialize;

/// The kinds of warning.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WarningKind {
    /// An extension the file uses (not requires) that pathwave ignores.
    IgnoredExtension,
    /// A feature pathwave does not render (alternative animation takes past the first,
    /// orthographic cameras, a clearcoat's own normal texture, a third UV set, a light's
    /// range).
    UnsupportedFeature,
    /// Data the file holds that has no part in a path-traced image, ignored: occlusion
    /// textures (the light transport computes occlusion) and metadata such as `KHR_xmp`.
    UnusedData,
    /// A texture whose image could not be decoded: the material's factor is used alone.
    TextureFallback,
    /// A value out of its range or not a number, replaced or clamped.
    InvalidValue,
    /// Triangles of zero area, skipped.
    DegenerateGeometry,
    /// No perspective camera: one that frames the scene's bounds is used.
    DefaultCamera,
    /// No emitters: a uniform white environment lights the scene.
    DefaultLighting,
    /// Samples whose value was not finite, dropped from the film.
    InvalidSamples,
    /// Film adds past the fixed-point range, clamped or wrapped: the image is wrong there.
    FilmSaturated,
    /// The device's pipeline cache could not be read or written (renders stay correct).
    PipelineCache,
}

/// One warning: its kind and what happened, said for a person.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub struct Warning {
    /// What kind of thing happened.
    pub kind: WarningKind,
    /// What happened, and where.
    pub message: String,
}

impl Warning {
    /// A warning of `kind`.
    pub fn new(kind: WarningKind, message: impl Into<String>) -> Warning {
        Warning {
            kind,
            message: message.into(),
        }
    }
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// The message, so that a warning reads as the text it says.
impl std::ops::Deref for Warning {
    type Target = str;
    fn deref(&self) -> &str {
        &self.message
    }
}

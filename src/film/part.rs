//! A render's film as a product: the image, the fixed-point sums it was made from, the AOVs and
//! a description of how it was made, in one multi-layer EXR. Parts over disjoint sample ranges
//! merge into the image one run over their union writes, bit for bit (the sums are integers).

use super::adaptive::{Adaptive, AdaptiveSums, LightSums};
use super::sums::{FilmSums, Sums};
use super::{write_atomically_with, Film};
use crate::integrator::{Integrator, Merging};
use crate::sampling::SamplerKind;
use crate::{Error, Result};
use exr::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What `PartInfo::format` says; a file with another is refused.
pub const FORMAT: &str = "pathwave-part/1";
/// The header attribute of the first layer that holds `PartInfo` as JSON.
pub const INFO_ATTRIBUTE: &str = "pathwave";
pub use crate::io::BUILD_ID;

/// Per-pixel sums of the AOVs: albedo R, G, B, normal X, Y, Z, depth (signed fixed point).
pub type AovSums = Sums<AOV_CHANNELS>;
/// Channels of the AOV sums (shared with the AOV kernel through the WGSL prelude).
pub const AOV_CHANNELS: usize = 7;

/// Extra images for denoisers and compositing, each the mean over the pixel's camera samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Aov {
    /// The first hit's albedo (base colour × texture × vertex colour; 0 where nothing is hit).
    Albedo,
    /// The first hit's shading normal in world space (0 where nothing is hit).
    Normal,
    /// The distance from the camera to the first hit (0 where nothing is hit).
    Depth,
}

impl Aov {
    /// The layer's name and its channels, with their offset in `AovSums`.
    fn layer(self) -> (&'static str, &'static [&'static str], usize) {
        match self {
            Aov::Albedo => ("albedo", &["R", "G", "B"], 0),
            Aov::Normal => ("normal", &["X", "Y", "Z"], 3),
            Aov::Depth => ("depth", &["Z"], 6),
        }
    }
}

/// The layers of `info`'s AOVs from their sums (means over each pixel's count where the
/// render was adaptive).
fn aov_layers(
    info: &PartInfo,
    aovs: Option<&AovSums>,
    adaptive: Option<&AdaptiveSums>,
) -> Vec<AovLayer> {
    let Some(aovs) = aovs else {
        return Vec::new();
    };
    let means = match adaptive {
        Some(a) => aovs.signed_means_per_pixel(&a.counts),
        None => aovs.signed_means(info.sample_count()),
    };
    info.settings
        .aovs
        .iter()
        .map(|aov| {
            let (name, channels, at) = aov.layer();
            let data = (0..channels.len())
                .map(|c| means.iter().map(|m| m[at + c]).collect())
                .collect();
            AovLayer {
                name,
                channels,
                data,
            }
        })
        .collect()
}

/// One AOV as an image: its layer name, its channels' names and their per-pixel means.
pub struct AovLayer {
    /// The EXR layer's name: "albedo", "normal" or "depth".
    pub name: &'static str,
    /// The layer's channel names, in `data`'s order.
    pub channels: &'static [&'static str],
    /// Per channel, the per-pixel means (row-major, row 0 at the top).
    pub data: Vec<Vec<f32>>,
}

/// Everything about a render that must match for its parts to merge.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PartSettings {
    /// The integrator that drew the samples.
    pub integrator: Integrator,
    /// Path segments; -1 = unbounded.
    pub max_depth: i64,
    /// The render's seed.
    pub seed: u32,
    /// The sampler that drew the numbers (parts from before samplers are independent).
    #[serde(default)]
    pub sampler: SamplerKind,
    /// The samples per pixel zsobol laid out (0 for the other samplers, which have none).
    #[serde(default)]
    pub sampler_budget: u32,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// The sums are exact (false for `--splat float`, whose f32 sums depend on the order).
    pub exact: bool,
    /// The AOVs the part holds sums of, in the EXR's layer order.
    pub aovs: Vec<Aov>,
    /// Adaptive sampling, where the render sampled adaptively (the part then holds each
    /// pixel's count and the sums `film::adaptive` keeps).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adaptive: Option<Adaptive>,
    /// Vertex merging's options, where the integrator merges (vcm, bpm, ppm): the radius of
    /// each iteration depends on them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub merging: Option<Merging>,
}

/// How a part was made.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PartInfo {
    /// Always `FORMAT`.
    pub format: String,
    /// The version of pathwave that rendered it (Cargo's package version).
    pub pathwave_version: String,
    /// The `BUILD_ID` of the code that rendered it.
    pub build: String,
    /// The scene's path as given on the command line.
    pub scene_file: String,
    /// `Scene::fingerprint`: the content the integrators read.
    pub scene_hash: String,
    /// What must match for parts to merge.
    pub settings: PartSettings,
    /// The samples START..END of every pixel that the sums hold.
    pub samples: [u32; 2],
    /// The range the render was asked for (a checkpoint or a time-limited part holds fewer).
    pub requested: [u32; 2],
    /// The backends and devices the samples came from ("cpu", or "vulkan: `<device>`"); a merge
    /// lists each once.
    pub backends: Vec<String>,
    /// Wall-clock seconds spent rendering (summed over merged parts and resumed runs).
    pub wall_seconds: f64,
    /// Samples whose estimate was not finite and was dropped.
    pub invalid_samples: u64,
    /// Film adds past the fixed-point range (clamped or wrapped): the image is wrong there.
    #[serde(default)]
    pub saturated: u64,
}

impl PartInfo {
    /// Samples per pixel the sums hold: END − START of `samples`.
    pub fn sample_count(&self) -> u64 {
        self.samples[1].saturating_sub(self.samples[0]) as u64
    }
}

/// A film with its sums and description.
#[derive(Clone, Debug)]
pub struct Part {
    /// How the part was made.
    pub info: PartInfo,
    /// Per-pixel sums of the image's samples in 32.32 fixed point.
    pub sums: FilmSums,
    /// Per-pixel sums of the AOVs, where the render kept them.
    pub aovs: Option<AovSums>,
    /// An adaptive render's counts and other sums (`PartSettings::adaptive`).
    pub adaptive: Option<AdaptiveSums>,
}

fn bad(path: &Path, message: impl Into<String>) -> Error {
    Error::Image {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

impl Part {
    /// The image of the samples the sums hold.
    pub fn image(&self) -> Film {
        image_of(&self.info, &self.sums, self.adaptive.as_ref())
    }

    /// The layers of the requested AOVs.
    pub fn aov_layers(&self) -> Vec<AovLayer> {
        aov_layers(&self.info, self.aovs.as_ref(), self.adaptive.as_ref())
    }

    /// Writes the multi-layer EXR atomically: the image first (what viewers show), the AOVs,
    /// then the sums as u32 word pairs.
    pub fn save(&self, path: &Path) -> Result<()> {
        let sums = PartSums {
            image: &self.sums,
            aovs: self.aovs.as_ref(),
            adaptive: self.adaptive.as_ref(),
        };
        save(path, &self.info, sums)
    }
}

/// The image of a part's sums: over its sample count, or each pixel's where it is adaptive.
fn image_of(info: &PartInfo, sums: &FilmSums, adaptive: Option<&AdaptiveSums>) -> Film {
    match adaptive {
        Some(a) => a.image(sums),
        None => sums.to_film(info.sample_count()),
    }
}

/// A part's sums, borrowed: the image's, the AOVs' and an adaptive render's.
#[derive(Clone, Copy)]
pub struct PartSums<'a> {
    /// The image's sums.
    pub image: &'a FilmSums,
    /// The AOVs' sums, where the render kept them.
    pub aovs: Option<&'a AovSums>,
    /// An adaptive render's counts and other sums.
    pub adaptive: Option<&'a AdaptiveSums>,
}

/// `Part::save` of borrowed sums (no copy of a large film to write it).
pub fn save(path: &Path, info: &PartInfo, sums: PartSums) -> Result<()> {
    let view = PartView { info, sums };
    write_atomically_with(path, |out| view.encode(path, out))
}

/// A part's pieces, borrowed.
struct PartView<'a> {
    info: &'a PartInfo,
    sums: PartSums<'a>,
}

/// An EXR layer of the part's size.
type PartLayer = Layer<AnyChannels<FlatSamples>>;
/// A layer's channels.
type Channels = SmallVec<[AnyChannel<FlatSamples>; 4]>;

/// Channel c's low and high words of every pixel.
fn words<const N: usize>(sums: &Sums<N>, c: usize) -> (Vec<u32>, Vec<u32>) {
    (
        sums.sums.iter().map(|s| s[c] as u32).collect(),
        sums.sums.iter().map(|s| (s[c] >> 32) as u32).collect(),
    )
}

/// The word-pair channels of `sums`, named `names[c]`.lo and .hi.
fn sum_channels<const N: usize>(sums: &Sums<N>, names: [&str; N]) -> Channels {
    let mut list = SmallVec::new();
    for (c, name) in names.into_iter().enumerate() {
        let (lo, hi) = words(sums, c);
        list.push(AnyChannel::new(
            format!("{name}.lo").as_str(),
            FlatSamples::U32(lo),
        ));
        list.push(AnyChannel::new(
            format!("{name}.hi").as_str(),
            FlatSamples::U32(hi),
        ));
    }
    list
}

const RGB: [&str; 3] = ["R", "G", "B"];
const AOV_NAMES: [&str; AOV_CHANNELS] = ["0", "1", "2", "3", "4", "5", "6"];

impl PartView<'_> {
    fn layer(&self, name: &str, channels: Channels) -> PartLayer {
        let (w, h) = (
            self.sums.image.width as usize,
            self.sums.image.height as usize,
        );
        Layer::new(
            (w, h),
            LayerAttributes::named(name),
            Encoding::FAST_LOSSLESS,
            AnyChannels::sort(channels),
        )
    }

    /// The image's layer (what viewers show), with the description in its header.
    fn image_layer(&self, path: &Path) -> Result<PartLayer> {
        let image = image_of(self.info, self.sums.image, self.sums.adaptive);
        let mut rgb = Channels::new();
        for (c, name) in RGB.into_iter().enumerate() {
            let data = image.pixels.iter().map(|p| p[c]).collect();
            rgb.push(AnyChannel::new(name, FlatSamples::F32(data)));
        }
        drop(image);
        let mut first = self.layer("image", rgb);
        let json = serde_json::to_string(&self.info).map_err(|e| bad(path, e.to_string()))?;
        first.attributes.other.insert(
            Text::from(INFO_ATTRIBUTE),
            AttributeValue::Text(Text::from_bytes_unchecked(json.as_bytes().into())),
        );
        Ok(first)
    }

    /// The sums' layers: the image's, the AOVs', and an adaptive render's counts and sums.
    fn sum_layers(&self) -> Vec<PartLayer> {
        let mut layers = vec![self.layer("sums", sum_channels(self.sums.image, RGB))];
        if let Some(aovs) = self.sums.aovs {
            layers.push(self.layer("aov_sums", sum_channels(aovs, AOV_NAMES)));
        }
        if let Some(a) = self.sums.adaptive {
            let counts = AnyChannel::new("N", FlatSamples::U32(a.counts.clone()));
            layers.push(self.layer("counts", SmallVec::from_iter([counts])));
            layers.push(self.layer("odd_sums", sum_channels(&a.odd, RGB)));
            if let Some(l) = &a.light {
                layers.push(self.layer("light_sums", sum_channels(&l.all, RGB)));
                layers.push(self.layer("light_odd_sums", sum_channels(&l.odd, RGB)));
            }
        }
        layers
    }

    fn encode(&self, path: &Path, out: &mut std::io::BufWriter<std::fs::File>) -> Result<()> {
        let (w, h) = (
            self.sums.image.width as usize,
            self.sums.image.height as usize,
        );
        let mut layers = vec![self.image_layer(path)?];
        for AovLayer {
            name,
            channels,
            data,
        } in aov_layers(self.info, self.sums.aovs, self.sums.adaptive)
        {
            let list = channels
                .iter()
                .zip(data)
                .map(|(c, d)| AnyChannel::new(*c, FlatSamples::F32(d)))
                .collect();
            layers.push(self.layer(name, list));
        }
        layers.extend(self.sum_layers());
        let image = Image::from_layers(
            ImageAttributes::new(IntegerBounds::from_dimensions((w, h))),
            layers,
        );
        // Sequential writing keeps the chunk order, so the same part gives the same bytes.
        image
            .write()
            .non_parallel()
            .to_buffered(out)
            .map_err(|e| match e {
                exr::error::Error::Io(io) => Error::write(path, io),
                other => bad(path, format!("cannot encode EXR: {other}")),
            })
    }
}

impl Part {
    /// Reads a part written by `save`; a foreign or truncated EXR, or one from another format
    /// version, is an error that says so.
    pub fn load(path: &Path) -> Result<Part> {
        if !path.exists() {
            return Err(Error::io(
                path,
                std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
            ));
        }
        let image = read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .all_layers()
            .all_attributes()
            .non_parallel()
            .from_file(path)
            .map_err(|e| match e {
                exr::error::Error::Io(io) => Error::io(path, io),
                other => bad(path, format!("not a readable EXR ({other})")),
            })?;
        let info = read_info(path, &image)?;
        let layers = SumLayers {
            path,
            layers: &image.layer_data,
            width: info.settings.width,
            height: info.settings.height,
        };
        // The channels first: their layer's size is checked against the description before a
        // film of that size is made (a forged description cannot ask for any amount of memory).
        let sums = layers.sums("sums", RGB)?;
        let aovs = if info.settings.aovs.is_empty() {
            None
        } else {
            Some(layers.sums("aov_sums", AOV_NAMES)?)
        };
        let adaptive = match info.settings.adaptive {
            Some(_) => Some(layers.adaptive(&info)?),
            None => None,
        };
        if info.samples[0] > info.samples[1] {
            return Err(bad(
                path,
                format!(
                    "sample range {}..{} is empty",
                    info.samples[0], info.samples[1]
                ),
            ));
        }
        Ok(Part {
            info,
            sums,
            aovs,
            adaptive,
        })
    }
}

/// The `PartInfo` that `save` put in the first layer's header of `image` (read from `path`).
fn read_info(path: &Path, image: &FlatImage) -> Result<PartInfo> {
    let info_text = image
        .layer_data
        .first()
        .and_then(|l| l.attributes.other.get(&Text::from(INFO_ATTRIBUTE)))
        .ok_or_else(|| {
            bad(
                path,
                "not a pathwave part: the EXR has no 'pathwave' attribute (render it with \
                 pathwave to an .exr)",
            )
        })?;
    let AttributeValue::Text(text) = info_text else {
        return Err(bad(path, "the 'pathwave' attribute is not text"));
    };
    let json = std::str::from_utf8(text.bytes())
        .map_err(|_| bad(path, "the 'pathwave' attribute is not UTF-8"))?;
    let value: serde_json::Value = serde_json::from_str(json)
        .map_err(|e| bad(path, format!("the 'pathwave' attribute is not JSON: {e}")))?;
    if value["format"] != FORMAT {
        return Err(bad(
            path,
            format!(
                "part format {} is not {FORMAT}, which this pathwave reads",
                value["format"]
            ),
        ));
    }
    serde_json::from_value(value)
        .map_err(|e| bad(path, format!("the part's description is incomplete: {e}")))
}

/// A part's layers (read from `path`), whose sum channels must be `width` × `height`, as its
/// description says.
struct SumLayers<'a> {
    path: &'a Path,
    layers: &'a [Layer<AnyChannels<FlatSamples>>],
    width: u32,
    height: u32,
}

impl SumLayers<'_> {
    /// An adaptive part's counts and sums (bdpt's with its t = 1 splats); counts past the
    /// part's samples are refused.
    fn adaptive(&self, info: &PartInfo) -> Result<AdaptiveSums> {
        let counts = self.channel("counts", "N")?.to_vec();
        if let Some(n) = counts.iter().find(|&&n| n as u64 > info.sample_count()) {
            return Err(bad(
                self.path,
                format!(
                    "a pixel's count {n} is more than the part's {} samples",
                    info.sample_count()
                ),
            ));
        }
        let light = match info.settings.integrator {
            Integrator::Bdpt => Some(LightSums {
                all: self.sums("light_sums", RGB)?,
                odd: self.sums("light_odd_sums", RGB)?,
            }),
            _ => None,
        };
        Ok(AdaptiveSums {
            counts,
            odd: self.sums("odd_sums", RGB)?,
            light,
        })
    }

    /// The sums of `layer`, channel c from the word pairs of `names[c]`.
    fn sums<const N: usize>(&self, layer: &str, names: [&str; N]) -> Result<Sums<N>> {
        let channels = names
            .iter()
            .map(|name| self.word_pairs(layer, name))
            .collect::<Result<Vec<_>>>()?;
        let mut sums = Sums::<N>::new(self.width, self.height);
        for (c, channel) in channels.iter().enumerate() {
            for (s, v) in sums.sums.iter_mut().zip(channel) {
                s[c] = *v;
            }
        }
        Ok(sums)
    }

    /// The 64-bit sums of channel `name` of `layer`, from its `.lo` and `.hi` words.
    fn word_pairs(&self, layer: &str, name: &str) -> Result<Vec<u64>> {
        let lo = self.channel(layer, &format!("{name}.lo"))?;
        let hi = self.channel(layer, &format!("{name}.hi"))?;
        Ok(lo
            .iter()
            .zip(hi)
            .map(|(&l, &h)| (h as u64) << 32 | l as u64)
            .collect())
    }

    /// Channel `name` of `layer`: width × height u32 samples, or an error that says what is not.
    fn channel(&self, layer: &str, name: &str) -> Result<&[u32]> {
        let (path, w, h) = (self.path, self.width, self.height);
        let pixels = w as usize * h as usize;
        let l = self
            .layers
            .iter()
            .find(|l| l.attributes.layer_name.as_ref() == Some(&Text::from(layer)))
            .ok_or_else(|| bad(path, format!("the part has no '{layer}' layer")))?;
        if (l.size.x(), l.size.y()) != (w as usize, h as usize) {
            return Err(bad(
                path,
                format!(
                    "layer '{layer}' is {}x{}, not {w}x{h}",
                    l.size.x(),
                    l.size.y()
                ),
            ));
        }
        let c = l
            .channel_data
            .list
            .iter()
            .find(|c| c.name == *name)
            .ok_or_else(|| bad(path, format!("layer '{layer}' has no channel {name}")))?;
        match &c.sample_data {
            FlatSamples::U32(v) if v.len() == pixels => Ok(v),
            _ => Err(bad(
                path,
                format!("channel {layer}.{name} is not {pixels} u32 samples"),
            )),
        }
    }
}

/// Why part `b` cannot join part `a` (same scene and settings), or None.
fn incompatibility(a: &PartInfo, b: &PartInfo) -> Option<String> {
    if a.scene_hash != b.scene_hash {
        return Some(format!(
            "it rendered another scene ({} with content hash {}…, not {} with {}…)",
            b.scene_file,
            &b.scene_hash[..b.scene_hash.len().min(12)],
            a.scene_file,
            &a.scene_hash[..a.scene_hash.len().min(12)]
        ));
    }
    if a.settings != b.settings {
        let (x, y) = (
            serde_json::to_value(&a.settings).unwrap_or_default(),
            serde_json::to_value(&b.settings).unwrap_or_default(),
        );
        let differ: Vec<String> = x
            .as_object()
            .into_iter()
            .flatten()
            .filter(|(k, v)| y.get(k.as_str()) != Some(v))
            .map(|(k, v)| format!("{k} {} (not {v})", y[k.as_str()]))
            .collect();
        return Some(format!("its settings differ: {}", differ.join(", ")));
    }
    None
}

/// Checks that `part` (read from `path`) continues a render of `info`'s scene and settings, in
/// this build (`--resume`).
pub fn check_resumable(path: &Path, part: &PartInfo, render: &PartInfo) -> Result<()> {
    if part.build != render.build {
        return Err(bad(
            path,
            format!(
                "the checkpoint was written by another build of pathwave ({} {}, this is {} {}): \
                 its samples would not continue these",
                part.pathwave_version, part.build, render.pathwave_version, render.build
            ),
        ));
    }
    if let Some(why) = incompatibility(render, part) {
        return Err(bad(
            path,
            format!("cannot resume from this checkpoint: {why}"),
        ));
    }
    if part.requested != render.requested || part.samples[0] != render.requested[0] {
        return Err(bad(
            path,
            format!(
                "the checkpoint holds samples {}..{} of a render of {}..{}, not of {}..{}",
                part.samples[0],
                part.samples[1],
                part.requested[0],
                part.requested[1],
                render.requested[0],
                render.requested[1]
            ),
        ));
    }
    Ok(())
}

/// What a merge gives: the merged part and what the user should hear.
pub struct Merged {
    /// The merged part: the union of the sample ranges, the sums added.
    pub part: Part,
    /// What the user should hear (parts from different builds or backends).
    pub warnings: Vec<String>,
}

/// Merges parts over disjoint sample ranges that together cover one range without a gap.
pub fn merge(parts: Vec<(PathBuf, Part)>) -> Result<Merged> {
    let Some((first_path, first)) = parts.first() else {
        return Err(Error::Settings("merge needs at least one part".into()));
    };
    for (path, p) in &parts {
        check_mergeable(first_path, &first.info, path, &p.info)?;
    }
    let mut order: Vec<usize> = (0..parts.len()).collect();
    order.sort_by_key(|&i| parts[i].1.info.samples);
    for pair in order.windows(2) {
        check_adjacent(&parts[pair[0]], &parts[pair[1]])?;
    }
    let (backends, mut warnings) = backends_and_builds(&parts);
    let (lo, hi) = (
        parts[order[0]].1.info.samples[0],
        parts[*order.last().unwrap_or(&0)].1.info.samples[1],
    );
    let total = Totals::of(&parts);
    if total.saturated > 0 {
        warnings.push(format!(
            "{} film sums passed the fixed-point range (a pixel's sum 2^32) and \
             wrapped: the image is wrong there",
            total.saturated
        ));
    }
    let info = PartInfo {
        samples: [lo, hi],
        requested: [lo, hi],
        backends,
        wall_seconds: total.wall_seconds,
        invalid_samples: total.invalid_samples,
        saturated: total.saturated,
        ..first.info.clone()
    };
    Ok(Merged {
        part: Part {
            info,
            sums: total.sums,
            aovs: total.aovs,
            adaptive: total.adaptive,
        },
        warnings,
    })
}

/// Refuses part `b` (from `path`) where it cannot join part `a` (from `first`): another scene
/// or settings, or sums that are not exact.
fn check_mergeable(first: &Path, a: &PartInfo, path: &Path, b: &PartInfo) -> Result<()> {
    if let Some(why) = incompatibility(a, b) {
        return Err(bad(
            path,
            format!("does not merge with {}: {why}", first.display()),
        ));
    }
    if !b.settings.exact {
        return Err(bad(
            path,
            "its sums are not exact (rendered with --splat float): parts of such renders \
             do not merge into one run's image",
        ));
    }
    Ok(())
}

/// Refuses parts whose sample ranges, `a`'s before `b`'s, overlap or leave a gap.
fn check_adjacent((pa, a): &(PathBuf, Part), (pb, b): &(PathBuf, Part)) -> Result<()> {
    let (ra, rb) = (a.info.samples, b.info.samples);
    if rb[0] < ra[1] {
        return Err(bad(
            pb,
            format!(
                "its samples {}..{} overlap {}..{} of {}: samples {}..{} would count twice",
                rb[0],
                rb[1],
                ra[0],
                ra[1],
                pa.display(),
                rb[0],
                rb[1].min(ra[1])
            ),
        ));
    }
    if rb[0] > ra[1] {
        return Err(Error::Settings(format!(
            "samples {}..{} are missing: {} ends at {} and {} starts at {}",
            ra[1],
            rb[0],
            pa.display(),
            ra[1],
            pb.display(),
            rb[0]
        )));
    }
    Ok(())
}

/// The backends the parts came from, each once, and the warnings of a merge across builds or
/// backends.
fn backends_and_builds(parts: &[(PathBuf, Part)]) -> (Vec<String>, Vec<String>) {
    let first = &parts[0].1;
    let mut warnings = Vec::new();
    let mut backends: Vec<String> = Vec::new();
    for (_, p) in parts {
        for b in &p.info.backends {
            if !backends.contains(b) {
                backends.push(b.clone());
            }
        }
        if p.info.build != first.info.build {
            warnings.push(format!(
                "the parts come from different builds of pathwave ({} and {}); their samples \
                 are independent only if both draw the same numbers",
                first.info.build, p.info.build
            ));
        }
    }
    if backends.len() > 1 {
        warnings.push(format!(
            "the parts' backends differ ({}): the sums merge exactly, but the image is not the \
             one either backend alone renders",
            backends.join(", ")
        ));
    }
    warnings.dedup();
    (backends, warnings)
}

/// The parts' sums and counts added up.
struct Totals {
    sums: FilmSums,
    aovs: Option<AovSums>,
    adaptive: Option<AdaptiveSums>,
    wall_seconds: f64,
    invalid_samples: u64,
    /// Film adds past the fixed-point range: in the parts, and in adding their sums.
    saturated: u64,
}

impl Totals {
    /// Adds up `parts`, in their order (the first's size and AOVs for all).
    fn of(parts: &[(PathBuf, Part)]) -> Totals {
        let first = &parts[0].1;
        let mut sums = FilmSums::new(first.sums.width, first.sums.height);
        let mut aovs = first.aovs.as_ref().map(|a| AovSums::new(a.width, a.height));
        let bdpt = first.info.settings.integrator == Integrator::Bdpt;
        let (w, h) = (first.sums.width, first.sums.height);
        let mut adaptive = (first.adaptive.as_ref()).map(|_| AdaptiveSums::new(w, h, bdpt));
        let (mut wall, mut invalid, mut saturated) = (0.0, 0, 0);
        for (_, p) in parts {
            saturated += sums.add(&p.sums);
            if let (Some(all), Some(mine)) = (&mut aovs, &p.aovs) {
                all.add(mine);
            }
            if let (Some(all), Some(mine)) = (&mut adaptive, &p.adaptive) {
                saturated += all.add(mine);
            }
            wall += p.info.wall_seconds;
            invalid += p.info.invalid_samples;
            saturated += p.info.saturated;
        }
        Totals {
            sums,
            aovs,
            adaptive,
            wall_seconds: wall,
            invalid_samples: invalid,
            saturated,
        }
    }
}

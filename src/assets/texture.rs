//! Textures on the CPU: an sRGB8 mip chain, the sampler state glTF describes, and the sampling
//! rule both renderers follow.
//!
//! Filtering is done in shader code, not by the GPU's fixed-function sampler, so that the f64
//! reference can do exactly the same arithmetic: hardware filtering weights have as few as 4 bits
//! of sub-texel precision (Vulkan's minimum `subTexelPrecisionBits`), which alone could exceed the
//! 1-step error bound. `docs/import.md` states the rule.

use glam::{DVec2, DVec3};

/// How texture coordinates outside `[0, 1]` are folded back.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Wrap {
    #[default]
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

/// Texel filtering within one mip level.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Filter {
    Nearest,
    #[default]
    Linear,
}

/// Sampler state, as a glTF sampler gives it (defaults: repeat, linear, linear mipmaps).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Sampler {
    pub wrap_u: Wrap,
    pub wrap_v: Wrap,
    pub mag: Filter,
    pub min: Filter,
    /// Filtering between mip levels when minifying; `None` samples level 0 only.
    pub mipmap: Option<Filter>,
}

impl Default for Sampler {
    fn default() -> Self {
        Self {
            wrap_u: Wrap::Repeat,
            wrap_v: Wrap::Repeat,
            mag: Filter::Linear,
            min: Filter::Linear,
            mipmap: Some(Filter::Linear),
        }
    }
}

/// One mip level: rows top to bottom, RGBA8 with sRGB-encoded colour and linear alpha.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureLevel {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<[u8; 4]>,
}

/// A decoded image and its mip chain down to 1x1.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureData {
    /// Where it came from, for messages and the inspector.
    pub label: String,
    pub levels: Vec<TextureLevel>,
    /// The PNG or JPEG file it was decoded from, kept so an export writes the very file rather
    /// than encoding the texels again (slower, and not the same bytes); `None` for textures
    /// made in memory or decoded from another format.
    pub encoded: Option<EncodedImage>,
}

/// An image file's bytes as glTF can hold them.
#[derive(Clone, Debug, PartialEq)]
pub struct EncodedImage {
    /// `image/png` or `image/jpeg`.
    pub mime_type: &'static str,
    pub bytes: std::sync::Arc<[u8]>,
}

/// `textures` within `budget` texels in all: while they exceed it, the texture with the most
/// texels loses its largest mip level (it is then sampled as the next level down, as a texture
/// half the size); a texture already at 1x1 is kept. Returns them and a warning per texture
/// made smaller, saying `why` ("does not fit this GPU's buffers ...").
pub fn fit_to_texels(
    textures: &[std::sync::Arc<TextureData>],
    budget: usize,
    why: &str,
) -> (Vec<std::sync::Arc<TextureData>>, Vec<String>) {
    let mut fitted = textures.to_vec();
    let mut total: usize = fitted.iter().map(|t| t.texel_count()).sum();
    let mut shrunk = vec![false; fitted.len()];
    while total > budget {
        let Some(i) =
            (0..fitted.len()).filter(|&i| fitted[i].levels.len() > 1).max_by_key(|&i| fitted[i].texel_count())
        else {
            break;
        };
        let texture = &fitted[i];
        total -= texture.levels[0].texels.len();
        fitted[i] = std::sync::Arc::new(TextureData {
            label: texture.label.clone(),
            levels: texture.levels[1..].to_vec(),
            encoded: None,
        });
        shrunk[i] = true;
    }
    let warnings = fitted
        .iter()
        .zip(textures)
        .zip(shrunk)
        .filter(|(_, shrunk)| *shrunk)
        .map(|((used, original), _)| {
            format!(
                "texture {}: {}x{} {why}; drawn at {}x{}",
                original.label,
                original.width(),
                original.height(),
                used.width(),
                used.height()
            )
        })
        .collect();
    (fitted, warnings)
}

/// Largest width or height accepted for a texture (a 16k x 16k RGBA8 image is 1 GiB).
pub const MAX_TEXTURE_SIZE: u32 = 16384;

/// Why an image could not become a texture.
#[derive(Debug, thiserror::Error)]
pub enum TextureError {
    #[error("cannot decode the image: {0}")]
    Decode(#[from] image::ImageError),
    #[error("the image is {width}x{height}; expected at most {MAX_TEXTURE_SIZE} on each side")]
    TooLarge { width: u32, height: u32 },
    /// The decoder would fill the missing part of a cut-off file with grey, silently.
    #[error("the JPEG is cut short (no end-of-image marker after its image data, {bytes} bytes in all)")]
    TruncatedJpeg { bytes: usize },
}

/// Whether `bytes` are a JPEG whose image data has no end-of-image marker after it: the file was
/// cut short. In entropy-coded data a 0xFF byte is always followed by 0x00 or a restart marker,
/// so the last start-of-scan (FF DA) must be followed by an end-of-image (FF D9); an embedded
/// thumbnail's own markers come before the main image's scans.
pub fn is_truncated_jpeg(bytes: &[u8]) -> bool {
    if !bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
        return false;
    }
    let last = |marker: u8| bytes.windows(2).rposition(|w| w == [0xFF, marker]);
    match (last(0xDA), last(0xD9)) {
        (Some(scan), Some(end)) => end < scan,
        (_, None) => true,
        (None, Some(_)) => false,
    }
}

/// sRGB-encoded value in [0, 1] to linear.
pub fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

fn linear_to_srgb_unit(c: f64) -> f64 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 { c * 12.92 } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 }
}

impl TextureData {
    /// Decodes PNG or JPEG bytes and builds the mip chain.
    pub fn decode(bytes: &[u8], label: String) -> Result<Self, TextureError> {
        let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| TextureError::Decode(image::ImageError::IoError(e)))?;
        let mime_type = match reader.format() {
            Some(image::ImageFormat::Png) => Some("image/png"),
            Some(image::ImageFormat::Jpeg) => Some("image/jpeg"),
            _ => None,
        };
        let (width, height) = reader.into_dimensions()?;
        if width > MAX_TEXTURE_SIZE || height > MAX_TEXTURE_SIZE {
            return Err(TextureError::TooLarge { width, height });
        }
        if is_truncated_jpeg(bytes) {
            return Err(TextureError::TruncatedJpeg { bytes: bytes.len() });
        }
        let rgba = image::load_from_memory(bytes)?.into_rgba8();
        let (width, height) = rgba.dimensions();
        // The decoder's buffer becomes the texels without another pass where it can.
        let texels = bytemuck::allocation::try_cast_vec(rgba.into_raw())
            .unwrap_or_else(|(_, raw)| raw.chunks_exact(4).map(|p| [p[0], p[1], p[2], p[3]]).collect());
        let level = TextureLevel { width, height, texels };
        let encoded = mime_type.map(|mime_type| EncodedImage { mime_type, bytes: bytes.into() });
        Ok(Self { encoded, ..Self::from_level(level, label) })
    }

    /// A texture from its top level, with mips made by averaging 2x2 blocks in linear light.
    pub fn from_level(level: TextureLevel, label: String) -> Self {
        let mut levels = vec![level];
        while let Some(last) = levels.last().filter(|l| l.width > 1 || l.height > 1) {
            levels.push(downsample(last));
        }
        Self { label, levels, encoded: None }
    }

    pub fn width(&self) -> u32 {
        self.levels[0].width
    }

    pub fn height(&self) -> u32 {
        self.levels[0].height
    }

    /// Texels in all levels.
    pub fn texel_count(&self) -> usize {
        self.levels.iter().map(|l| l.texels.len()).sum()
    }

    /// Linear RGB at `uv` with level of detail `lod` (log2 of texels per pixel on level 0).
    pub fn sample(&self, sampler: &Sampler, uv: DVec2, lod: f64) -> DVec3 {
        if lod <= 0.0 || self.levels.len() == 1 {
            let filter = if lod <= 0.0 { sampler.mag } else { sampler.min };
            return sample_level(&self.levels[0], *sampler, uv, filter);
        }
        let last = (self.levels.len() - 1) as f64;
        match sampler.mipmap {
            None => sample_level(&self.levels[0], *sampler, uv, sampler.min),
            Some(Filter::Nearest) => {
                let level = (lod + 0.5).floor().min(last) as usize;
                sample_level(&self.levels[level], *sampler, uv, sampler.min)
            }
            Some(Filter::Linear) => {
                let lod = lod.min(last);
                let lower = lod.floor();
                let t = lod - lower;
                let a = sample_level(&self.levels[lower as usize], *sampler, uv, sampler.min);
                if t == 0.0 {
                    return a;
                }
                let b = sample_level(&self.levels[lower as usize + 1], *sampler, uv, sampler.min);
                a + (b - a) * t
            }
        }
    }
}

/// Folds texel index `i` into `0..size`.
pub fn wrap_index(i: i64, size: i64, wrap: Wrap) -> i64 {
    match wrap {
        Wrap::Repeat => i.rem_euclid(size),
        Wrap::ClampToEdge => i.clamp(0, size - 1),
        Wrap::MirroredRepeat => {
            let m = i.rem_euclid(2 * size);
            if m < size { m } else { 2 * size - 1 - m }
        }
    }
}

fn fetch(level: &TextureLevel, sampler: Sampler, x: i64, y: i64) -> DVec3 {
    let x = wrap_index(x, i64::from(level.width), sampler.wrap_u);
    let y = wrap_index(y, i64::from(level.height), sampler.wrap_v);
    let t = level.texels[(y * i64::from(level.width) + x) as usize];
    DVec3::new(t[0].into(), t[1].into(), t[2].into()).map(|c| srgb_to_linear(c / 255.0))
}

fn sample_level(level: &TextureLevel, sampler: Sampler, uv: DVec2, filter: Filter) -> DVec3 {
    let size = DVec2::new(level.width.into(), level.height.into());
    let texel = uv * size;
    match filter {
        Filter::Nearest => fetch(level, sampler, texel.x.floor() as i64, texel.y.floor() as i64),
        Filter::Linear => {
            let f = texel - 0.5;
            let base = f.floor();
            let t = f - base;
            let (x, y) = (base.x as i64, base.y as i64);
            let top = fetch(level, sampler, x, y).lerp(fetch(level, sampler, x + 1, y), t.x);
            let bottom = fetch(level, sampler, x, y + 1).lerp(fetch(level, sampler, x + 1, y + 1), t.x);
            top.lerp(bottom, t.y)
        }
    }
}

fn downsample(level: &TextureLevel) -> TextureLevel {
    let (width, height) = ((level.width / 2).max(1), (level.height / 2).max(1));
    let tables = srgb_tables();
    let mut texels = Vec::with_capacity((width * height) as usize);
    for y in 0..height {
        for x in 0..width {
            let mut sum = [0.0f64; 4];
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let sx = (2 * x + dx).min(level.width - 1);
                let sy = (2 * y + dy).min(level.height - 1);
                let t = level.texels[(sy * level.width + sx) as usize];
                for c in 0..3 {
                    sum[c] += tables.linear[t[c] as usize];
                }
                sum[3] += f64::from(t[3]) / 255.0;
            }
            let encode = |c: usize| {
                if c < 3 { tables.encode(sum[c] / 4.0) } else { (sum[3] / 4.0 * 255.0).round() as u8 }
            };
            texels.push([encode(0), encode(1), encode(2), encode(3)]);
        }
    }
    TextureLevel { width, height, texels }
}

/// The sRGB conversions of 8-bit codes, computed once: the mip chain of a 4096² texture would
/// otherwise take 67 million `powf` calls.
struct SrgbTables {
    /// `srgb_to_linear(code / 255)` for each code.
    linear: [f64; 256],
    /// `thresholds[c]`: the smallest linear value that [`srgb8_of_linear`] encodes as `c + 1`
    /// (and 2, past every value, at 255).
    thresholds: [f64; 256],
    /// The code of each bucket's start: bucket `i` holds linear values from `i / BUCKETS`.
    bucket_codes: Vec<u8>,
}

/// Buckets of [`SrgbTables::bucket_codes`]: fine enough that a bucket spans about one code
/// where the curve is steepest (near black).
const BUCKETS: usize = 4096;

impl SrgbTables {
    /// [`srgb8_of_linear`], exactly: the number of thresholds at or below `linear`, counted
    /// from its bucket's first code.
    fn encode(&self, linear: f64) -> u8 {
        let linear = linear.clamp(0.0, 1.0);
        let mut code = self.bucket_codes[(linear * BUCKETS as f64) as usize] as usize;
        while self.thresholds[code] <= linear {
            code += 1;
        }
        code as u8
    }
}

/// A linear value in [0, 1] to the 8-bit sRGB code: encoded, rounded to the nearest code.
fn srgb8_of_linear(linear: f64) -> u8 {
    (linear_to_srgb_unit(linear) * 255.0).round() as u8
}

fn srgb_tables() -> &'static SrgbTables {
    static TABLES: std::sync::OnceLock<SrgbTables> = std::sync::OnceLock::new();
    TABLES.get_or_init(|| {
        let linear = std::array::from_fn(|code| srgb_to_linear(code as f64 / 255.0));
        // srgb8_of_linear never decreases as its argument grows, so each code's first value is
        // found by bisection over the f64s themselves (as integers, they order the same way).
        let thresholds: [f64; 256] = std::array::from_fn(|c| {
            if c == 255 {
                return 2.0;
            }
            let code = c as u8 + 1;
            let (mut below, mut at) = (0.0f64.to_bits(), 1.0f64.to_bits());
            while at - below > 1 {
                let mid = below + (at - below) / 2;
                if srgb8_of_linear(f64::from_bits(mid)) >= code { at = mid } else { below = mid }
            }
            f64::from_bits(at)
        });
        let bucket_codes =
            (0..=BUCKETS).map(|i| thresholds.partition_point(|&t| t <= i as f64 / BUCKETS as f64) as u8).collect();
        SrgbTables { linear, thresholds, bucket_codes }
    })
}

/// A 2D affine map of texture coordinates (`KHR_texture_transform`): `uv' = m * (u, v, 1)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    pub rows: [[f64; 3]; 2],
}

impl Default for UvTransform {
    fn default() -> Self {
        Self { rows: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] }
    }
}

impl UvTransform {
    /// `translation * rotation * scale`, as `KHR_texture_transform` defines it.
    pub fn from_offset_rotation_scale(offset: DVec2, rotation_rad: f64, scale: DVec2) -> Self {
        let (s, c) = rotation_rad.sin_cos();
        // The ratified extension's rotation has rows (cos, sin), (-sin, cos): with v pointing
        // down the image, a positive angle turns the texture counter-clockwise on screen. The
        // sample model TextureTransformTest shows which way is right (its green markers).
        Self { rows: [[c * scale.x, s * scale.y, offset.x], [-s * scale.x, c * scale.y, offset.y]] }
    }

    pub fn apply(&self, uv: DVec2) -> DVec2 {
        let [a, b] = self.rows;
        DVec2::new(a[0] * uv.x + a[1] * uv.y + a[2], b[0] * uv.x + b[1] * uv.y + b[2])
    }

    /// Applies only the linear part (to derivatives).
    pub fn apply_vector(&self, d: DVec2) -> DVec2 {
        let [a, b] = self.rows;
        DVec2::new(a[0] * d.x + a[1] * d.y, b[0] * d.x + b[1] * d.y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fitting_to_a_budget_drops_the_largest_levels_first_and_says_so() {
        let square = |size: u32, label: &str| {
            std::sync::Arc::new(TextureData::from_level(
                TextureLevel { width: size, height: size, texels: vec![[9, 9, 9, 255]; (size * size) as usize] },
                label.into(),
            ))
        };
        let textures = [square(16, "big"), square(8, "mid"), square(2, "small")];
        let total: usize = textures.iter().map(|t| t.texel_count()).sum();
        let (fitted, warnings) = fit_to_texels(&textures, total - 200, "is past the budget");
        assert_eq!(fitted[0].width(), 8, "the largest lost its top level");
        assert_eq!((fitted[1].width(), fitted[2].width()), (8, 2), "the others kept");
        assert!(fitted.iter().map(|t| t.texel_count()).sum::<usize>() <= total - 200);
        assert_eq!(warnings, ["texture big: 16x16 is past the budget; drawn at 8x8"]);
        let (same, none) = fit_to_texels(&textures, total, "is past the budget");
        assert!(none.is_empty() && same.iter().zip(&textures).all(|(a, b)| std::sync::Arc::ptr_eq(a, b)));
    }

    fn checker() -> TextureData {
        let texels = (0..16).map(|i| if (i % 4 + i / 4) % 2 == 0 { [255, 255, 255, 255] } else { [0, 0, 0, 255] });
        TextureData::from_level(TextureLevel { width: 4, height: 4, texels: texels.collect() }, "checker".into())
    }

    #[test]
    fn the_tables_encode_exactly_as_the_formula() {
        let tables = srgb_tables();
        for code in 0..=255u8 {
            assert_eq!(tables.linear[code as usize], srgb_to_linear(f64::from(code) / 255.0));
        }
        // Every threshold and its neighbours, and the averages a 2x2 block can have.
        for &t in &tables.thresholds[..255] {
            for x in [f64::from_bits(t.to_bits() - 1), t, f64::from_bits(t.to_bits() + 1)] {
                assert_eq!(tables.encode(x), srgb8_of_linear(x), "{x}");
            }
        }
        let mut state = 12345u64;
        for _ in 0..200_000 {
            let mut sum = 0.0;
            for _ in 0..4 {
                state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
                sum += tables.linear[(state >> 56) as usize];
            }
            assert_eq!(tables.encode(sum / 4.0), srgb8_of_linear(sum / 4.0), "{sum}");
        }
        assert_eq!((tables.encode(0.0), tables.encode(1.0)), (0, 255));
    }

    #[test]
    fn mip_chain_goes_down_to_one_texel_and_averages_in_linear_light() {
        let t = checker();
        assert_eq!(t.levels.iter().map(|l| (l.width, l.height)).collect::<Vec<_>>(), [(4, 4), (2, 2), (1, 1)]);
        // Half white, half black averages to linear 0.5, which is sRGB 188.
        assert_eq!(t.levels[2].texels[0], [188, 188, 188, 255]);
    }

    #[test]
    fn wrap_modes_fold_indices() {
        assert_eq!([-1, 0, 3, 4, 5].map(|i| wrap_index(i, 4, Wrap::Repeat)), [3, 0, 3, 0, 1]);
        assert_eq!([-1, 0, 3, 4, 5].map(|i| wrap_index(i, 4, Wrap::ClampToEdge)), [0, 0, 3, 3, 3]);
        assert_eq!([-1, 0, 3, 4, 5, 8].map(|i| wrap_index(i, 4, Wrap::MirroredRepeat)), [0, 0, 3, 3, 2, 0]);
    }

    #[test]
    fn linear_filtering_at_a_texel_centre_returns_the_texel() {
        let t = checker();
        let s = Sampler::default();
        assert_eq!(t.sample(&s, DVec2::new(0.125, 0.125), -1.0), DVec3::ONE);
        assert_eq!(t.sample(&s, DVec2::new(0.375, 0.125), -1.0), DVec3::ZERO);
        let between = t.sample(&s, DVec2::new(0.25, 0.125), -1.0);
        assert!((between - DVec3::splat(0.5)).abs().max_element() < 1e-12);
    }

    #[test]
    fn texture_transform_matches_the_extension_definition() {
        let m = UvTransform::from_offset_rotation_scale(DVec2::new(0.5, 0.0), std::f64::consts::FRAC_PI_2, DVec2::ONE);
        // Rotation by +90 degrees maps (1, 0) to (0, -1), then the offset.
        assert!(m.apply(DVec2::new(1.0, 0.0)).abs_diff_eq(DVec2::new(0.5, -1.0), 1e-12));
    }
}

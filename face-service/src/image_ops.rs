//! Image decoding and the two resamplings the pipeline needs: a letterbox into the detector's
//! square input and a similarity warp onto the descriptor network's face chip.

use anyhow::{Context, Result};
use image::{ImageFormat, ImageReader, RgbImage};
use std::io::Cursor;

/// Frames larger than this are refused rather than decoded (a hostile JPEG header can claim
/// gigapixels).
pub const MAX_SIDE: u32 = 4096;
/// ... and so are frames of more pixels than a 4K UHD camera's (3840 x 2160, above every robot
/// camera in use: 640 x 480 to 1920 x 1080), read from the header before any decoding: a
/// solid 4096 x 4096 JPEG of a few hundred kB would otherwise cost ~17 Mpixels of decoding
/// and 50 MB of memory per request.
pub const MAX_PIXELS: u64 = 3840 * 2160;

pub fn decode_jpeg(bytes: &[u8]) -> Result<RgbImage> {
    use image::ImageDecoder;
    let mut reader = ImageReader::with_format(Cursor::new(bytes), ImageFormat::Jpeg);
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_SIDE);
    limits.max_image_height = Some(MAX_SIDE);
    limits.max_alloc = Some(128 << 20);
    reader.limits(limits);
    let decoder = reader.into_decoder().context("not a decodable JPEG")?;
    let (w, h) = decoder.dimensions();
    anyhow::ensure!(
        u64::from(w) * u64::from(h) <= MAX_PIXELS,
        "the JPEG is {w} x {h}, more pixels than the limit of {MAX_PIXELS} (4K UHD)"
    );
    let img = image::DynamicImage::from_decoder(decoder)
        .context("not a decodable JPEG")?
        .into_rgb8();
    anyhow::ensure!(
        img.width() > 0 && img.height() > 0,
        "the JPEG has no pixels"
    );
    Ok(img)
}

/// A JPEG of one colour (a decompression bomb at 4096 x 4096: small file, many pixels).
pub fn solid_jpeg(w: u32, h: u32) -> Vec<u8> {
    let img = RgbImage::from_pixel(w, h, image::Rgb([200, 60, 60]));
    let mut out = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 50)
        .encode_image(&img)
        .expect("encoding into memory");
    out
}

pub fn load_image(path: &std::path::Path) -> Result<RgbImage> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    decode_jpeg(&bytes).with_context(|| format!("decoding {}", path.display()))
}

pub fn encode_jpeg(img: &RgbImage, quality: u8) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, quality).encode_image(img)?;
    Ok(out)
}

/// The image scaled by `scale` into the top-left corner of a black `size`x`size` square.
pub struct Letterbox {
    pub pixels: RgbImage,
    pub scale: f32,
}

pub fn letterbox(img: &RgbImage, size: u32) -> Letterbox {
    let scale = size as f32 / img.width().max(img.height()) as f32;
    let w = ((img.width() as f32 * scale).round() as u32).clamp(1, size);
    let h = ((img.height() as f32 * scale).round() as u32).clamp(1, size);
    let resized = image::imageops::resize(img, w, h, image::imageops::FilterType::Triangle);
    let mut pixels = RgbImage::new(size, size);
    image::imageops::replace(&mut pixels, &resized, 0, 0);
    Letterbox { pixels, scale }
}

/// Bilinear sample with edge clamping.
#[inline]
fn sample(img: &RgbImage, x: f32, y: f32) -> [f32; 3] {
    let (w, h) = (img.width() as i32, img.height() as i32);
    // Clamped first: a wild transform must sample the border, not overflow.
    let x = if x.is_finite() {
        x.clamp(-1.0, w as f32)
    } else {
        0.0
    };
    let y = if y.is_finite() {
        y.clamp(-1.0, h as f32)
    } else {
        0.0
    };
    let x0 = x.floor() as i32;
    let y0 = y.floor() as i32;
    let fx = x - x0 as f32;
    let fy = y - y0 as f32;
    let raw = img.as_raw();
    let px = |xx: i32, yy: i32| {
        let xx = xx.clamp(0, w - 1) as usize;
        let yy = yy.clamp(0, h - 1) as usize;
        let i = (yy * w as usize + xx) * 3;
        [raw[i] as f32, raw[i + 1] as f32, raw[i + 2] as f32]
    };
    let (a, b, c, d) = (
        px(x0, y0),
        px(x0 + 1, y0),
        px(x0, y0 + 1),
        px(x0 + 1, y0 + 1),
    );
    let mut out = [0.0; 3];
    for k in 0..3 {
        let top = a[k] + (b[k] - a[k]) * fx;
        let bottom = c[k] + (d[k] - c[k]) * fx;
        out[k] = top + (bottom - top) * fy;
    }
    out
}

/// A similarity transform `src = a * dst + b` over complex numbers (rotation + scale +
/// translation), mapping chip coordinates back into the source image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Similarity {
    pub a: (f32, f32),
    pub b: (f32, f32),
}

impl Similarity {
    /// The transform that takes `dst[i]` onto `src[i]` for two point pairs.
    pub fn from_pairs(src: [[f32; 2]; 2], dst: [[f32; 2]; 2]) -> Option<Similarity> {
        let (sx, sy) = (src[1][0] - src[0][0], src[1][1] - src[0][1]);
        let (dx, dy) = (dst[1][0] - dst[0][0], dst[1][1] - dst[0][1]);
        let den = dx * dx + dy * dy;
        let finite = src.iter().chain(&dst).flatten().all(|v| v.is_finite());
        if den < 1e-6 || !finite {
            return None;
        }
        // a = s / d (complex division)
        let a = ((sx * dx + sy * dy) / den, (sy * dx - sx * dy) / den);
        let b = (
            src[0][0] - (a.0 * dst[0][0] - a.1 * dst[0][1]),
            src[0][1] - (a.1 * dst[0][0] + a.0 * dst[0][1]),
        );
        Some(Similarity { a, b })
    }

    #[inline]
    pub fn apply(&self, p: [f32; 2]) -> [f32; 2] {
        [
            self.a.0 * p[0] - self.a.1 * p[1] + self.b.0,
            self.a.1 * p[0] + self.a.0 * p[1] + self.b.1,
        ]
    }
}

/// Renders the `size`x`size` chip whose pixel centres map into `img` through `t`, as RGB
/// floats in 0..255, row-major HWC.
pub fn warp(img: &RgbImage, t: &Similarity, size: u32) -> Vec<f32> {
    let mut out = Vec::with_capacity((size * size * 3) as usize);
    for v in 0..size {
        for u in 0..size {
            let p = t.apply([u as f32 + 0.5, v as f32 + 0.5]);
            out.extend_from_slice(&sample(img, p[0] - 0.5, p[1] - 0.5));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn similarity_maps_the_pairs() {
        let src = [[10.0, 20.0], [30.0, 25.0]];
        let dst = [[47.5, 46.6], [100.5, 46.6]];
        let t = Similarity::from_pairs(src, dst).unwrap();
        for i in 0..2 {
            let p = t.apply(dst[i]);
            assert!((p[0] - src[i][0]).abs() < 1e-3 && (p[1] - src[i][1]).abs() < 1e-3);
        }
        assert!(Similarity::from_pairs(src, [dst[0], dst[0]]).is_none());
    }

    #[test]
    fn warp_with_identity_reproduces_the_image() {
        let img = RgbImage::from_fn(8, 8, |x, y| image::Rgb([(x * 30) as u8, (y * 30) as u8, 7]));
        let t = Similarity::from_pairs([[0.0, 0.0], [1.0, 0.0]], [[0.0, 0.0], [1.0, 0.0]]).unwrap();
        let chip = warp(&img, &t, 8);
        assert_eq!(chip[(3 * 8 + 5) * 3], 150.0);
        assert_eq!(chip[(3 * 8 + 5) * 3 + 1], 90.0);
    }

    #[test]
    fn garbage_is_an_error_not_a_panic() {
        assert!(decode_jpeg(b"definitely not a jpeg").is_err());
        // A decompression bomb: one colour, 4096 x 4096, a small file. Refused from its header.
        let bomb = solid_jpeg(4096, 4096);
        assert!(bomb.len() < 1 << 20, "{} bytes", bomb.len());
        let e = decode_jpeg(&bomb).unwrap_err().to_string();
        assert!(e.contains("4096 x 4096") && e.contains("limit"), "{e}");
        // A real camera's frame still decodes.
        assert_eq!(
            decode_jpeg(&solid_jpeg(1920, 1080)).unwrap().dimensions(),
            (1920, 1080)
        );
        assert!(decode_jpeg(&[0xff, 0xd8, 0xff, 0xe0, 0, 16]).is_err());
    }

    fn solid_jpeg(w: u32, h: u32) -> Vec<u8> {
        super::solid_jpeg(w, h)
    }
}

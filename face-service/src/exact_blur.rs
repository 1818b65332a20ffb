//! A Gaussian blur that gives the same pixels on every machine: the kernel comes from additions,
//! multiplications and divisions only (no libm `exp`/`powf`, whose last bit differs between
//! hosts and CPU variants), rounded to integer weights, and the convolution is integer. The
//! generated image pool uses it so that its JPEGs, and so the recorded outcomes keyed by their
//! SHA-256, are the same wherever the pool is generated.

use image::RgbImage;

/// Weights in 1/2^16, summing to exactly 2^16.
const ONE: u32 = 1 << 16;

/// e^-x for x >= 0, by halving into [0, 1/2], a Taylor series there, and squaring back.
fn exp_neg(mut x: f64) -> f64 {
    let mut halvings = 0;
    while x > 0.5 {
        x /= 2.0;
        halvings += 1;
    }
    let (mut term, mut sum) = (1.0f64, 1.0f64);
    for n in 1..=20 {
        term *= -x / n as f64;
        sum += term;
    }
    for _ in 0..halvings {
        sum *= sum;
    }
    sum
}

/// Integer weights for offsets -r..=r, r = ceil(3 sigma).
fn kernel(sigma: f32) -> Vec<u32> {
    let sigma = f64::from(sigma.max(0.01));
    let r = (3.0 * sigma).ceil() as i64;
    let w: Vec<f64> = (-r..=r)
        .map(|i| exp_neg((i * i) as f64 / (2.0 * sigma * sigma)))
        .collect();
    let total: f64 = w.iter().sum();
    let mut q: Vec<u32> = w
        .iter()
        .map(|v| (v / total * f64::from(ONE)).round() as u32)
        .collect();
    // Rounding leaves the sum a few units off: the centre takes the difference.
    let sum: u32 = q.iter().sum();
    let centre = q.len() / 2;
    q[centre] = (q[centre] + ONE).saturating_sub(sum);
    q
}

/// One pass along x (`horizontal`) or y, edges clamped.
fn pass(img: &RgbImage, q: &[u32], horizontal: bool) -> RgbImage {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let r = (q.len() / 2) as i64;
    RgbImage::from_fn(img.width(), img.height(), |x, y| {
        let mut acc = [ONE / 2; 3];
        for (k, &wk) in q.iter().enumerate() {
            let d = k as i64 - r;
            let (sx, sy) = if horizontal {
                ((x as i64 + d).clamp(0, w - 1), y as i64)
            } else {
                (x as i64, (y as i64 + d).clamp(0, h - 1))
            };
            let p = img.get_pixel(sx as u32, sy as u32);
            for c in 0..3 {
                acc[c] += wk * u32::from(p[c]);
            }
        }
        image::Rgb(acc.map(|a| (a >> 16).min(255) as u8))
    })
}

pub fn blur(img: &RgbImage, sigma: f32) -> RgbImage {
    let q = kernel(sigma);
    pass(&pass(img, &q, true), &q, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_neg_matches_the_library_to_a_few_ulps() {
        for i in 0..2000 {
            let x = i as f64 * 0.01;
            let (a, b) = (exp_neg(x), (-x).exp());
            assert!((a - b).abs() <= 1e-13 * b.max(1e-300), "{x}: {a} vs {b}");
        }
    }

    #[test]
    fn the_kernel_sums_to_one_and_is_symmetric() {
        for s in [0.31f32, 0.7, 1.0, 1.39] {
            let q = kernel(s);
            assert_eq!(q.iter().sum::<u32>(), ONE, "{s}");
            assert!(q.iter().eq(q.iter().rev()), "{s}: {q:?}");
            assert!(q[q.len() / 2] > q[0], "{s}: {q:?}");
        }
    }

    #[test]
    fn a_flat_image_stays_flat_and_an_edge_is_softened() {
        let flat = RgbImage::from_pixel(9, 7, image::Rgb([37, 200, 255]));
        assert_eq!(blur(&flat, 1.2), flat);
        let edge = RgbImage::from_fn(10, 3, |x, _| image::Rgb([if x < 5 { 0 } else { 255 }; 3]));
        let b = blur(&edge, 1.0);
        let row: Vec<u8> = (0..10).map(|x| b.get_pixel(x, 1)[0]).collect();
        assert!(row.windows(2).all(|p| p[0] <= p[1]), "{row:?}");
        assert!(
            row[4] > 0 && row[5] < 255 && row[0] == 0 && row[9] == 255,
            "{row:?}"
        );
    }
}

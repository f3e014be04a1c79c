//! Mirror averaging: the network's disparity of an image averaged with that of its mirror image.
//!
//! Mirroring a cylinder image maps column `x` to `W − 1 − x`, which is exactly `θ ↦ −θ`
//! (`θ(x) = 2π(x + 0.5)/W − π`, [`crate::camera::Cylinder`]): the scene reflected in the
//! vertical plane `X = 0`, as plausible a scene as the original. It holds as well for a crop
//! centred on the forward direction (the FOV crops of [`crate::synth`]). A depth network should
//! commute with the mirror `M`; a trained one does not exactly (its filters are not symmetric),
//! and
//!
//! `D̄(I) = ½·(D(I) + M(D(M(I))))`
//!
//! cancels the part of its error that is odd under `M`, at the cost of a second forward pass.
//! This is the post-processing of Godard et al. (2017) without its edge ramp (the ramp hides the
//! occlusion band of a *stereo*-trained network; a monocular one has none).
//!
//! Rotations of the 360° cylinder (`θ ↦ θ + 2πs/W`) are symmetries too, but averaging over
//! them does not help: the trained network's outputs for 2, 4 or 8 evenly spaced rotations
//! agreed with the unrotated one to within 1e-4 on every validation metric
//! (`docs/depth-network.md`, "Inference").
//!
//! ```
//! use cylstereo::depth::mirror_average;
//! // A "network" that adds the column index to its input is not mirror-equivariant:
//! let net = |v: &[f32]| -> Vec<f32> {
//!     v.iter().enumerate().map(|(i, x)| x + (i % 4) as f32).collect()
//! };
//! // averaged with its mirror image, the column term becomes its mean (W − 1)/2.
//! assert_eq!(mirror_average(&[0.0; 8], 4, net), [1.5; 8]);
//! ```

/// Reverses every row of `width` values in place: any number of row-major planes
/// (`[C, H, W]`, `[B, C, H, W]`) are mirrored as images, `x ↦ W − 1 − x`.
///
/// # Panics
/// If `width` is 0 or does not divide `values.len()` (the caller's layout is wrong).
pub fn mirror_rows(values: &mut [f32], width: usize) {
    assert!(width > 0 && values.len().is_multiple_of(width), "{} values are not rows of {width}", values.len());
    values.chunks_exact_mut(width).for_each(<[f32]>::reverse);
}

/// `D̄(I)` of the module docs: `forward` maps planes with rows of `width` values (the image
/// `input`, then its mirror image) to outputs with rows of `width` values.
///
/// # Panics
/// If `width` does not divide the input's or the outputs' lengths, or the two outputs differ
/// in length.
pub fn mirror_average(input: &[f32], width: usize, mut forward: impl FnMut(&[f32]) -> Vec<f32>) -> Vec<f32> {
    let mut direct = forward(input);
    let mut image = input.to_vec();
    mirror_rows(&mut image, width);
    let mut mirrored = forward(&image);
    mirror_rows(&mut mirrored, width);
    assert_eq!(direct.len(), mirrored.len(), "outputs of different sizes");
    direct.iter_mut().zip(&mirrored).for_each(|(d, m)| *d = 0.5 * (*d + m));
    direct
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(n: usize) -> Vec<f32> {
        (0..n).map(|i| i as f32).collect()
    }

    #[test]
    fn rows_are_reversed_and_mirroring_twice_is_the_identity() {
        let mut v = ramp(6);
        mirror_rows(&mut v, 3);
        assert_eq!(v, [2.0, 1.0, 0.0, 5.0, 4.0, 3.0]);
        mirror_rows(&mut v, 3);
        assert_eq!(v, ramp(6));
    }

    #[test]
    fn an_equivariant_network_is_unchanged() {
        // A pointwise function commutes with every permutation of columns.
        let net = |v: &[f32]| v.iter().map(|x| x * x + 1.0).collect::<Vec<_>>();
        let input = ramp(24);
        assert_eq!(mirror_average(&input, 8, net), net(&input));
    }

    #[test]
    fn the_mirror_image_is_what_the_network_sees_second() {
        let mut seen = Vec::new();
        let _ = mirror_average(&ramp(4), 4, |x| {
            seen.push(x.to_vec());
            x.to_vec()
        });
        assert_eq!(seen, [ramp(4), vec![3.0, 2.0, 1.0, 0.0]]);
    }

    #[test]
    fn a_width_of_one_averages_in_place() {
        let mut calls = 0.0;
        let out = mirror_average(&[0.0, 0.0], 1, |x| {
            calls += 1.0;
            x.iter().map(|v| v + calls).collect()
        });
        assert_eq!(out, [1.5, 1.5]);
    }

    #[test]
    #[should_panic(expected = "not rows of 4")]
    fn a_ragged_layout_is_a_bug() {
        mirror_rows(&mut [0.0; 6], 4);
    }
}

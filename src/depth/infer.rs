//! Depth from one panorama of any projection.
//!
//! 1. The panorama is reprojected (bilinear, supersampled) to the network's cylinder: the
//!    weights' `h_max` and input size, or an explicit size.
//! 2. The network predicts disparity there (finest scale): on the CPU with the packed
//!    [`CpuDispNet`] engine, on a GPU with burn ([`InferenceNet`]), by default averaged
//!    with its disparity of the mirror image ([`super::mirror`]).
//! 3. The disparity is brought back by [joint bilateral upsampling](super::guided) guided by the
//!    panorama at full resolution, to the **input's own camera** (same projection and size,
//!    pixel-aligned) or, with [`OutputCamera::Cylinder`], to the network's cylinder at the
//!    input's width and the network's aspect ratio.
//! 4. Depth = 1 / disparity. **Units are relative**: the network is trained self-supervised,
//!    so depth is known only up to one global scale per image (no metric scale).
//!
//! Pixels whose viewing direction lies outside the cylinder's band `|h| > h_max` (the rows near
//! the poles of an equirectangular image) are **NaN**: the network never saw them.
//! [`super::sphere`] fills them with the ground and ceiling planes fitted to the band (what the
//! `depth` and `stereo` commands do unless `--band-only`).

use super::cpu::{CpuDispNet, FeatureMap};
use super::device::DeviceChoice;
use super::guided::{GuidedConfig, guided_upsample};
use super::mirror::mirror_average;
use super::model::{DispNet, check_input_size};
use super::weights::WeightsInfo;
use crate::camera::{CameraError, Cylinder, PanoCamera};
use crate::pano::{DepthMap, Interp, Panorama, resample_rgb};
use burn::tensor::{Device, Tensor, TensorData};

/// Which camera the depth map is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OutputCamera {
    /// The input panorama's own projection and size.
    #[default]
    Input,
    /// The network's cylinder (its `h_max` and aspect) at the input's width.
    Cylinder,
}

/// Inference options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InferOptions {
    /// Network cylinder size `(W, H)`; `None` = the size in the weights' metadata.
    pub net_size: Option<(u32, u32)>,
    /// Output camera.
    pub output: OutputCamera,
    /// Upsampler parameters.
    pub guided: GuidedConfig,
    /// Average the network's disparity with that of the mirror image ([`super::mirror`]).
    pub mirror: bool,
}

impl Default for InferOptions {
    /// The weights' size, the input's camera, the default upsampler, mirror averaging on.
    fn default() -> Self {
        Self { net_size: None, output: OutputCamera::default(), guided: GuidedConfig::default(), mirror: true }
    }
}

/// Inference errors.
#[derive(Debug, thiserror::Error)]
pub enum InferError {
    /// The requested network size does not suit the network.
    #[error("--net-size: {0}")]
    NetSize(String),
    /// A camera could not be built.
    #[error(transparent)]
    Camera(#[from] CameraError),
}

/// A depth map and the camera it is in.
#[derive(Debug, Clone)]
pub struct DepthEstimate {
    /// Relative depth (1/disparity), NaN outside the cylinder's band.
    pub depth: DepthMap,
    /// The camera of `depth`.
    pub camera: PanoCamera,
    /// The network cylinder it was computed on.
    pub net: Cylinder,
}

/// The channel planes of an sRGB image (`[3, H, W]`, `[0, 1]`).
pub fn image_to_map(img: &image::Rgb32FImage) -> FeatureMap {
    let (w, h) = img.dimensions();
    let n = w as usize * h as usize;
    let mut planar = vec![0.0f32; 3 * n];
    for (i, px) in img.pixels().enumerate() {
        for c in 0..3 {
            planar[c * n + i] = px[c];
        }
    }
    FeatureMap::from_vec(3, h as usize, w as usize, planar)
}

/// `[1, C, H, W]` tensor of a feature map (e.g. an image's planes, [`image_to_map`]).
pub fn map_to_tensor(map: &FeatureMap, device: &Device) -> Tensor<4> {
    Tensor::from_data(TensorData::new(map.data.clone(), [1, map.channels, map.height, map.width]), device)
}

/// A network ready for inference where [`DeviceChoice`] puts it.
#[derive(Debug, Clone)]
pub enum InferenceNet {
    /// The packed CPU engine (the default: 1.2–3× faster than burn's flex backend and leaner,
    /// `benches/depth.rs`).
    Cpu(CpuDispNet),
    /// burn's network on its device (a GPU through wgpu).
    Burn(DispNet, Device),
}

impl InferenceNet {
    /// Places `net` (loaded on any burn device) on `choice`; `device` is the burn device
    /// `choice` resolves to (`choice.device()`), where `net` already lives for a GPU.
    pub fn new(net: DispNet, choice: DeviceChoice, device: &Device) -> Self {
        match choice {
            DeviceChoice::Cpu => Self::Cpu(CpuDispNet::new(&net)),
            DeviceChoice::Gpu => Self::Burn(net, device.clone()),
        }
    }

    /// Finest-scale disparity (`H·W` values, row-major) of an sRGB image's planes
    /// ([`image_to_map`]).
    pub fn disparity(&self, image: &FeatureMap) -> Vec<f32> {
        match self {
            Self::Cpu(net) => {
                let [finest, ..] = net.forward(image);
                finest.data
            }
            Self::Burn(net, device) => net
                .forward(map_to_tensor(image, device))
                .finest()
                .clone()
                .into_data()
                .try_into_vec::<f32>()
                .expect("f32 disparity"),
        }
    }
}

/// Runs `model` on `pano` and returns depth in the camera `options.output` asks for.
pub fn estimate_depth(
    model: &InferenceNet,
    info: &WeightsInfo,
    pano: &Panorama,
    options: &InferOptions,
) -> Result<DepthEstimate, InferError> {
    let (nw, nh) = options.net_size.unwrap_or(info.input_size);
    check_input_size(nw as usize, nh as usize).map_err(InferError::NetSize)?;
    let net = Cylinder::new(nw, nh, info.h_max)?;
    // Only the sRGB image is needed (not the linear HDR copy `Panorama::reprojected` also makes).
    let net_view = resample_rgb(&pano.image, &pano.camera, &PanoCamera::Cylinder(net), Interp::Bilinear);
    let planes = image_to_map(&net_view);
    let disp = if options.mirror {
        mirror_average(&planes.data, nw as usize, |x| {
            model.disparity(&FeatureMap::from_vec(3, nh as usize, nw as usize, x.to_vec()))
        })
    } else {
        model.disparity(&planes)
    };
    let camera = match options.output {
        OutputCamera::Input => pano.camera,
        OutputCamera::Cylinder => {
            let w = pano.size().0;
            let h = ((u64::from(w) * u64::from(nh)).div_ceil(u64::from(nw)) as u32).max(1);
            PanoCamera::Cylinder(Cylinder::new(w, h, info.h_max)?)
        }
    };
    let reprojected;
    let guide = if camera == pano.camera {
        &pano.image
    } else {
        reprojected = resample_rgb(&pano.image, &pano.camera, &camera, Interp::Bilinear);
        &reprojected
    };
    let mut depth = guided_upsample(&disp, &net, &net_view, guide, &camera, &options.guided);
    depth.data.iter_mut().for_each(|d| *d = d.recip());
    Ok(DepthEstimate { depth, camera, net })
}

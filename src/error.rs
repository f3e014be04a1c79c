//! [`Error`]: any failure of the library's steps, each module's own error kept as the cause
//! (`source()`), so a caller can match on the kind or just print it.

/// Any error of the library; each variant wraps one module's error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A panorama could not be read.
    #[error(transparent)]
    Pano(#[from] crate::pano::PanoError),
    /// A depth map could not be read.
    #[error(transparent)]
    DepthRead(#[from] crate::pano::DepthReadError),
    /// A depth map does not fit its panorama.
    #[error(transparent)]
    DepthMap(#[from] crate::pano::DepthError),
    /// No weights were given and the build has no bundled model.
    #[error(transparent)]
    NoWeights(#[from] crate::depth::NoWeights),
    /// The weights file is unusable.
    #[error(transparent)]
    Weights(#[from] crate::depth::WeightsError),
    /// A GPU was asked for and the build has no GPU support.
    #[error(transparent)]
    NoGpu(#[from] crate::depth::NoGpuSupport),
    /// Depth inference failed.
    #[error(transparent)]
    Infer(#[from] crate::depth::InferError),
    /// The depth beyond the network's band could not be filled.
    #[error(transparent)]
    Fill(#[from] crate::depth::FillError),
    /// A mesh could not be built.
    #[error(transparent)]
    Mesh(#[from] crate::mesh::MeshError),
    /// A mesh file could not be loaded.
    #[error(transparent)]
    MeshFile(#[from] crate::mesh::LoadError),
    /// Rendering failed (no adapter, a limit, a device error).
    #[error(transparent)]
    Render(#[from] crate::render::RenderError),
    /// Images could not be composed (sizes differ).
    #[error(transparent)]
    Compose(#[from] crate::render::ComposeError),
    /// A camera's parameters are invalid.
    #[error(transparent)]
    Camera(#[from] crate::camera::CameraError),
    /// The stereo camera's parameters are invalid.
    #[error(transparent)]
    Ods(#[from] crate::camera::OdsError),
    /// An output could not be written.
    #[error(transparent)]
    Output(#[from] crate::io::OutputError),
    /// A mesh could not be exported.
    #[error(transparent)]
    Export(#[from] crate::export::ExportError),
    /// Depth was asked of a [`crate::Converter`] made without a network.
    #[error("no depth network is loaded (the converter was made without one): give the depth map")]
    NoNetwork,
    /// The depth has no valid value to take a scale from.
    #[error("the depth map has no valid depth values")]
    NoDepth,
}

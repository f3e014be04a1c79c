//! The command line: one file per subcommand, each with an `Args` struct and a `run` function.
//! `main.rs` only calls [`run`].

mod average_weights;
mod batch;
mod common;
mod convert;
mod depth;
mod eval;
mod export_weights;
mod info;
mod init_weights;
mod mesh;
mod predict;
mod prepare_video;
mod render;
mod scene;
mod stereo;
mod synth;
mod train;
mod video;
mod view;

pub use common::{
    InputArgs, NetShapeArgs, OutputArgs, Stages, WeightsOutArgs, parse_size, progress_bar, with_progress,
};

use clap::{Parser, Subcommand};

/// cylstereo: one 360° photo in, stereo VR content out.
#[derive(Debug, Parser)]
#[command(name = "cylstereo", version, about, long_about = None)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// All subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render an omnidirectional stereo pair (left/right, over-under, anaglyph) of a scene.
    Stereo(stereo::StereoArgs),
    /// Run `stereo` over many photos (files, folders, lists), one output folder each, with a log.
    Batch(batch::BatchArgs),
    /// Render a novel view (pinhole or panorama) of a scene from any pose.
    Render(render::RenderArgs),
    /// Estimate relative depth of a panorama with the cylindrical DispNet.
    Depth(depth::DepthArgs),
    /// Build a mesh (GLB or OBJ) from a panorama and its depth map.
    Mesh(mesh::MeshArgs),
    /// Reproject a panorama or depth map between equirectangular and cylindrical.
    Convert(convert::ConvertArgs),
    /// Show what the tool makes of an input file.
    Info(info::InfoArgs),
    /// Render synthetic panoramic drives with ground-truth depth and poses (training layout).
    Synth(synth::SynthArgs),
    /// Evaluate predicted depth or poses against ground truth (SfMLearner's metrics).
    Eval(eval::EvalArgs),
    /// Train the depth network self-supervised on cylindrical video (SfMLearner on the cylinder).
    Train(train::TrainArgs),
    /// Predict depth maps and trajectories of a training run on a dataset split (for `eval`).
    Predict(predict::PredictArgs),
    /// Write a training run's depth network in the weights format of `cylstereo depth`.
    ExportWeights(export_weights::ExportWeightsArgs),
    /// Convert a panoramic video (file or folder of equirectangular frames) into a training dataset.
    PrepareVideo(prepare_video::PrepareVideoArgs),
    /// Write a randomly initialised (untrained) depth network's weights.
    InitWeights(init_weights::InitWeightsArgs),
    /// Average weight files, snapshots of one training run, parameter by parameter.
    AverageWeights(average_weights::AverageWeightsArgs),
    /// Convert a 360° video into a stereo 360° MP4 (over-under, left eye on top, with its audio and
    /// the Spherical Video V2 metadata headset players and YouTube read).
    Video(video::VideoArgs),
    /// Serve a local WebXR viewer of a `stereo` output folder (or of a photo, converted first).
    View(view::ViewArgs),
}

/// Parses the command line and runs the chosen command.
pub fn run() -> anyhow::Result<()> {
    dispatch(Cli::parse())
}

/// Runs the command line `args` (the first item is the program name) in this process, as the
/// binary would.
pub fn run_args<I, T>(args: I) -> anyhow::Result<()>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    dispatch(Cli::try_parse_from(args)?)
}

fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Mesh(a) => mesh::run(a),
        Command::Convert(a) => convert::run(a),
        Command::Info(a) => info::run(a),
        Command::Stereo(a) => stereo::run(a),
        Command::Batch(a) => batch::run(a),
        Command::Render(a) => render::run(a),
        Command::Depth(a) => depth::run(a),
        Command::InitWeights(a) => init_weights::run(a),
        Command::AverageWeights(a) => average_weights::run(a),
        Command::Synth(a) => synth::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Train(a) => train::run(a),
        Command::Predict(a) => predict::run(a),
        Command::ExportWeights(a) => export_weights::run(a),
        Command::PrepareVideo(a) => prepare_video::run(a),
        Command::Video(a) => video::run(a),
        Command::View(a) => view::run(a),
    }
}

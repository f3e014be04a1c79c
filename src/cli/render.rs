//! `cylstereo render`: a novel view of a scene — a pinhole camera at any pose, or a whole
//! panorama (equirectangular or cylindrical) from a moved centre.

use super::scene::SceneArgs;
use super::{OutputArgs, Stages, parse_size};
use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use cylstereo::camera::{Cylinder, Equirect, PanoCamera, Pinhole, Pose};
use cylstereo::io::check_output;
use cylstereo::pano::write_png;
use cylstereo::render::background::Fill;
use cylstereo::{Converter, StereoOptions, View};
use glam::DVec3;
use image::DynamicImage;
use std::path::PathBuf;

/// `--view` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ViewArg {
    /// A perspective image.
    Pinhole,
    /// A full equirectangular panorama.
    Equirect,
    /// A full cylindrical panorama (`--out-h-max`).
    Cylinder,
}

/// A camera pose on the command line: `X,Y,Z[,YAW,PITCH,ROLL]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseArg {
    /// Centre in metres, camera frame of the source (X right, Y down, Z forward).
    pub position: DVec3,
    /// Yaw, pitch, roll in degrees (see [`Pose::from_yaw_pitch_roll`]).
    pub angles_deg: [f64; 3],
}

impl PoseArg {
    /// The camera-to-world pose.
    pub fn pose(&self) -> Pose {
        let [y, p, r] = self.angles_deg.map(f64::to_radians);
        Pose::from_yaw_pitch_roll(y, p, r, self.position)
    }
}

/// Parses `X,Y,Z` or `X,Y,Z,YAW,PITCH,ROLL` (metres, degrees).
pub fn parse_pose(s: &str) -> Result<PoseArg, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>().map_err(|e| format!("pose '{s}': '{t}': {e}")))
        .collect::<Result<_, _>>()?;
    if v.iter().any(|x| !x.is_finite()) {
        return Err(format!("pose '{s}': values must be finite"));
    }
    match v[..] {
        [x, y, z] => Ok(PoseArg { position: DVec3::new(x, y, z), angles_deg: [0.0; 3] }),
        [x, y, z, yaw, pitch, roll] => Ok(PoseArg { position: DVec3::new(x, y, z), angles_deg: [yaw, pitch, roll] }),
        _ => Err(format!("pose '{s}' must be X,Y,Z or X,Y,Z,YAW,PITCH,ROLL (metres, degrees)")),
    }
}

/// Arguments of `render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The scene.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Output PNG.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Camera pose `X,Y,Z[,YAW,PITCH,ROLL]`: position in metres in the source camera frame
    /// (X right, Y down, Z forward); yaw turns right, pitch up, roll clockwise, in degrees.
    #[arg(long, value_parser = parse_pose, default_value = "0,0,0", allow_hyphen_values = true)]
    pub pose: PoseArg,
    /// What kind of image to render.
    #[arg(long, value_enum, default_value_t = ViewArg::Pinhole)]
    pub view: ViewArg,
    /// Horizontal field of view of a pinhole view, degrees.
    #[arg(long, default_value_t = 90.0)]
    pub fov: f64,
    /// Output size WxH (default 1024x768 pinhole, 2048x1024 equirect, 2048x652 cylinder).
    #[arg(long, value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// tan of the half vertical FOV of a cylindrical view.
    #[arg(long, default_value_t = 1.0)]
    pub out_h_max: f64,
    /// Leave uncovered pixels black instead of filling them from the source panorama.
    #[arg(long)]
    pub black: bool,
    /// Output policy.
    #[command(flatten)]
    pub out: OutputArgs,
}

/// Runs `render`.
pub fn run(args: RenderArgs) -> Result<()> {
    check_output(&args.output, args.out.force)?;
    if !(args.fov > 0.0 && args.fov < 180.0) {
        bail!("--fov must be in (0, 180) degrees (got {})", args.fov);
    }
    // read, [depth,] [mesh,] render, write.
    let from_photo = args.scene.mesh.is_none();
    let estimating = from_photo && args.scene.depth.is_none();
    let mut stages = Stages::new(3 + u64::from(from_photo) + u64::from(estimating), "render");
    let pose = args.pose.pose();
    // No ODS eyes here: the far layer covers the pose's move alone.
    let opts = StereoOptions { ipd: 0.0, layer_moves_m: pose.translation.length(), ..StereoOptions::default() };
    let loaded = args.scene.load(&mut stages, &opts)?;
    stages.println(format!("scale: {}", loaded.scale));
    stages.start("render");
    let view = match args.view {
        ViewArg::Pinhole => {
            let (w, h) = args.size.unwrap_or((1024, 768));
            View::Pinhole(Pinhole::from_hfov(w, h, args.fov).context("--fov/--size")?)
        }
        ViewArg::Equirect | ViewArg::Cylinder => {
            let cam = if args.view == ViewArg::Equirect {
                let (w, h) = args.size.unwrap_or((2048, 1024));
                PanoCamera::Equirect(Equirect::new(w, h)?)
            } else {
                let w = args.size.map_or(2048, |s| s.0);
                // Square pixels at the horizon: H/W = 2·h_max / 2π.
                let h =
                    args.size.map_or((f64::from(w) * args.out_h_max / std::f64::consts::PI).round() as u32, |s| s.1);
                PanoCamera::Cylinder(Cylinder::new(w, h.max(1), args.out_h_max)?)
            };
            View::Panorama(cam)
        }
    };
    let fill = if args.black { Fill::Black } else { Fill::Backdrop };
    let backdrop = loaded.pano.as_ref().map(|(p, _)| p);
    let img = Converter::without_network().render_view(&loaded.mesh, backdrop, &view, &pose, fill)?;
    stages.done("render");
    stages.start("write");
    let (w, h) = img.dimensions();
    write_png(&args.output, args.out.force, &DynamicImage::ImageRgb8(img))?;
    stages.done("write");
    stages.finish();
    println!("{}: {w}x{h}", args.output.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poses_parse_with_and_without_angles() {
        let p = parse_pose("0.1,-0.2,0.3").unwrap();
        assert_eq!(p.position, DVec3::new(0.1, -0.2, 0.3));
        assert_eq!(p.angles_deg, [0.0; 3]);
        let q = parse_pose("0,0,0,90,-10,5").unwrap();
        assert_eq!(q.angles_deg, [90.0, -10.0, 5.0]);
        assert!(parse_pose("1,2").is_err());
        assert!(parse_pose("1,2,x").is_err());
        assert!(parse_pose("1,2,inf").is_err());
    }
}

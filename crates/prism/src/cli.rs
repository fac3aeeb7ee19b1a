//! Command-line arguments.

use clap::{Args as ClapArgs, Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "prism",
    version,
    about = "A Whitted ray tracer for course .ray scenes, NFF, OBJ and PLY"
)]
pub struct Args {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Render a scene to an image (the built-in scene when no file is given).
    Render(RenderArgs),
    /// Load scene files, print their diagnostics and one summary line each.
    Check(CheckArgs),
    /// Describe a scene: dialect, counts, bounding box, camera, files, memory.
    Info(InfoArgs),
}

#[derive(ClapArgs)]
pub struct CheckArgs {
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Treat warnings as errors.
    #[arg(long)]
    pub strict: bool,
    #[arg(long, value_name = "BYTES", default_value = "1G", value_parser = parse_size, help = MAX_INPUT_HELP)]
    pub max_input_size: u64,
}

#[derive(ClapArgs)]
pub struct InfoArgs {
    pub file: PathBuf,
    /// Treat warnings as errors.
    #[arg(long)]
    pub strict: bool,
    #[arg(long, value_name = "BYTES", default_value = "1G", value_parser = parse_size, help = MAX_INPUT_HELP)]
    pub max_input_size: u64,
}

const MAX_INPUT_HELP: &str =
    "Largest input file read (scene, include, texture): bytes, or with K, M, G (1024-based)";

/// `4096`, `64K`, `512M`, `2G` (binary multiples).
fn parse_size(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let (digits, unit) = match t.char_indices().last() {
        Some((i, c)) if c.is_ascii_alphabetic() => (&t[..i], c.to_ascii_uppercase()),
        _ => (t, 'B'),
    };
    let shift = match unit {
        'B' => 0,
        'K' => 10,
        'M' => 20,
        'G' => 30,
        'T' => 40,
        _ => return Err(format!("unknown unit `{unit}`; use K, M, G or T")),
    };
    let n: u64 = digits
        .parse()
        .map_err(|_| format!("`{text}` is not a size such as 4096, 64M or 2G"))?;
    n.checked_mul(1 << shift)
        .ok_or_else(|| format!("`{text}` is too large"))
}

#[derive(ClapArgs)]
pub struct RenderArgs {
    /// Scene file (.ray, .nff, .obj, .ply); omitted: the built-in scene.
    pub scene: Option<PathBuf>,
    /// Output image; the format follows the extension: .png .ppm .bmp .pfm
    /// .exr (a name without one is refused, except a device or FIFO, which
    /// gets PNG). Default: SCENE-STEM.png in the working directory
    /// (prism.png for the built-in scene), replacing a file of that name.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Image width (default 640, or the scene's own resolution).
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u32).range(1..))]
    pub width: Option<u32>,
    /// Image height (default 480, or the scene's own resolution).
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u32).range(1..))]
    pub height: Option<u32>,
    /// Samples per pixel (stratified, deterministic); 1 is the pixel centre.
    #[arg(long, default_value_t = 1)]
    pub samples: u32,
    /// Recursion depth of the ray from the eye.
    #[arg(long, default_value_t = 5)]
    pub depth: u32,
    /// Branches whose weight falls below this are not traced.
    #[arg(long, default_value_t = 1e-4)]
    pub cutoff: f32,
    /// Ignore shadows (every shadow factor is 1).
    #[arg(long)]
    pub no_shadows: bool,
    /// Shadow rays per sphere light (#light_sphere) for soft shadows.
    #[arg(long, default_value_t = 1)]
    pub light_samples: u32,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Time in seconds for key-framed scenes.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub time: f64,
    /// Also write an auxiliary image (depth, normal or id) next to the output,
    /// as OUTPUT-STEM.AOV.EXT.
    #[arg(long)]
    pub aov: Option<String>,
    /// Replace the camera: "ex,ey,ez,lx,ly,lz,ux,uy,uz,half_angle_deg": the
    /// eye, the point it looks at (a point, not a direction as in dialect
    /// c's `#camera`), the up vector and the half-height angle in degrees.
    #[arg(long, allow_hyphen_values = true)]
    pub camera: Option<String>,
    /// Replace the lights (repeatable). The syntax is in `help` rather than
    /// here because rustdoc would read its brackets as links.
    #[arg(
        long,
        allow_hyphen_values = true,
        help = "Replace the lights (repeatable): \"point,x,y,z[,r,g,b]\" or \"dir,dx,dy,dz[,r,g,b]\""
    )]
    pub light: Vec<String>,
    /// No progress bar and no closing line.
    #[arg(short, long)]
    pub quiet: bool,
    /// Treat warnings as errors.
    #[arg(long)]
    pub strict: bool,
    #[arg(long, value_name = "BYTES", default_value = "1G", value_parser = parse_size, help = MAX_INPUT_HELP)]
    pub max_input_size: u64,
}

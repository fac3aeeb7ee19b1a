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
    /// Take one pixel apart: its ray tree, every term at every hit, and the
    /// value the image stores.
    Explain(ExplainArgs),
    /// Compare two images: within-N, mean/max difference, PSNR, SSIM, FLIP.
    Diff(DiffArgs),
    /// Grade a class: every student's images against the scenes' references.
    Grade(GradeArgs),
}

#[derive(ClapArgs)]
pub struct ExplainArgs {
    /// Scene file (.ray, .nff, .obj, .ply).
    pub scene: PathBuf,
    /// The pixel "X,Y": column from the left, row from the top (as in the
    /// image file), both from 0.
    #[arg(long)]
    pub pixel: String,
    /// Print the tree as JSON instead of text.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub options: RenderOptionArgs,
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
    /// Also write an auxiliary image next to the output, as
    /// OUTPUT-STEM.AOV.EXT: depth, normal, id, or one term of the colour
    /// (emissive, ambient, diffuse, specular, reflected, transmitted;
    /// shadowed: the light the shadows removed).
    #[arg(long)]
    pub aov: Option<String>,
    /// No progress bar and no closing line.
    #[arg(short, long)]
    pub quiet: bool,
    #[command(flatten)]
    pub options: RenderOptionArgs,
}

/// The options that decide a render's pixels, shared by the commands that
/// render.
#[derive(ClapArgs)]
pub struct RenderOptionArgs {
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
    /// Treat warnings as errors.
    #[arg(long)]
    pub strict: bool,
    #[arg(long, value_name = "BYTES", default_value = "1G", value_parser = parse_size, help = MAX_INPUT_HELP)]
    pub max_input_size: u64,
}

#[derive(ClapArgs)]
pub struct DiffArgs {
    /// The reference image (.png .ppm .bmp .tga .jpg .pfm .exr); with
    /// --scene, your image.
    pub reference: PathBuf,
    /// The image compared with it (not with --scene).
    pub test: Option<PathBuf>,
    /// Render the reference from this scene (the render options below
    /// apply; the size defaults to your image's) and say which objects the
    /// differences lie on and which mistake explains them.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Levels (0-255) a channel may differ by and still count as within.
    #[arg(long, default_value_t = 2)]
    pub tolerance: u8,
    /// Fraction of pixels that must be within for the images to agree.
    #[arg(long, default_value_t = 0.995)]
    pub min_within: f64,
    /// Write the reference, the image and the FLIP heatmap side by side.
    #[arg(long)]
    pub heatmap: Option<PathBuf>,
    /// Print JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub options: RenderOptionArgs,
}

#[derive(ClapArgs)]
pub struct GradeArgs {
    /// The manifest (TOML): scenes, sizes, options, tolerance, points.
    pub manifest: PathBuf,
    /// The submissions: one folder per student, images named after the scenes.
    pub submissions: PathBuf,
    /// Where grades.csv, totals.csv, report.html and the cache of renders go.
    #[arg(short, long, default_value = "grades")]
    pub output: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Which images get FLIP and its heatmap: `failing` (the default) only
    /// those that fail, where the grader needs to see why; a passing
    /// image's FLIP is then "not computed" in grades.csv and "—" in the
    /// report (FLIP costs more than everything else and decides no grade).
    /// `all`: every image that differs from the reference.
    #[arg(long, value_enum, default_value_t = FlipArg::Failing)]
    pub flip: FlipArg,
}

/// `prism grade --flip`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum FlipArg {
    /// Only images that fail.
    Failing,
    /// Every compared image.
    All,
}

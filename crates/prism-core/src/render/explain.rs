//! One pixel taken apart (`prism explain`): the ray tree of each of its
//! samples, every term of the slides' formula at every hit, and the value
//! the image stores. The trees are recorded by an [`Observer`] riding the
//! renderer's own recursion, so their colours are the render's colours.

use super::camera::CameraRays;
use super::film::quantize;
use super::integrator::{Occluders, PixelState, Whitted};
use super::mesh_view;
use super::observe::{LightShare, Observer, RayKind, Untraced};
use super::options::RenderOptions;
use super::sampler::{stratified, Rng};
use super::shading::SurfaceColors;
use super::stats::RayStats;
use crate::error::Error;
use crate::geometry::{Ray, SurfaceHit, World};
use crate::scene::{Color, Material, Scene};
use glam::{Vec2, Vec3};

/// The explanation of one pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct PixelExplanation {
    /// Column, from the left.
    pub x: u32,
    /// Row, from the top (as in the image file).
    pub y: u32,
    /// Each sample's ray tree, in the order the render takes them.
    pub samples: Vec<SampleTree>,
    /// The average of the samples' colours: the linear, unclamped value
    /// the float formats store.
    pub color: Color,
    /// `color` clamped to \[0,1\].
    pub clamped: Color,
    /// The 8-bit value PNG, PPM and BMP store (SPEC 5).
    pub rgb8: [u8; 3],
}

/// One sample of a pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct SampleTree {
    /// Where in the pixel the camera ray passes, `[0,1)²` from its top-left
    /// corner (0.5, 0.5 is the centre).
    pub offset: Vec2,
    /// The camera ray and everything below it.
    pub ray: RayNode,
}

/// One ray of the tree.
#[derive(Clone, Debug, PartialEq)]
pub struct RayNode {
    /// Why it was traced.
    pub kind: RayKind,
    /// Where it starts.
    pub origin: Vec3,
    /// Its unit direction.
    pub direction: Vec3,
    /// Recursion levels left below it.
    pub depth: u32,
    /// The product of the `Ks`/`Kt` factors down to it (1 for the camera ray).
    pub weight: Color,
    /// What it met; `None` for a miss (its colour is the background).
    pub hit: Option<Box<HitNode>>,
    /// The colour it brings back.
    pub color: Color,
}

/// A ray's closest hit and the shading there.
#[derive(Clone, Debug, PartialEq)]
pub struct HitNode {
    /// The object (file order; see [`World::object_origin`]).
    pub object: u32,
    /// Distance along the ray.
    pub t: f32,
    /// The point hit.
    pub point: Vec3,
    /// The shading normal turned toward the ray (SPEC's `n`).
    pub normal: Vec3,
    /// The geometric normal as stored (outward for closed shapes).
    pub geometric_normal: Vec3,
    /// Whether the ray met the outside (`d·ng < 0`).
    pub front: bool,
    /// Whether the shape is closed (refracts) or thin (lets a transmitted
    /// ray pass straight on).
    pub closed: bool,
    /// The material's index in the scene.
    pub material: u32,
    /// Its name, if the file named it.
    pub material_name: String,
    /// Its refractive index.
    pub ior: f32,
    /// The colours at the point (texture applied to `Ka` and `Kd`).
    pub colors: SurfaceColors,
    /// The texture's colour at the point, if the material has one.
    pub texel: Option<Color>,
    /// `Ke`.
    pub emissive: Color,
    /// `Ka·(Ia + Σ IL_a)`.
    pub ambient: Color,
    /// Every light's share, in the scene's light order.
    pub lights: Vec<LightShare>,
    /// The mirror ray, or why there is none.
    pub reflected: Child,
    /// The transmitted ray, or why there is none.
    pub transmitted: Child,
}

/// A reflected or transmitted branch.
#[derive(Clone, Debug, PartialEq)]
pub enum Child {
    /// It was traced; its contribution is the parent's `Ks` (or `Kt`) times
    /// its colour.
    Traced(RayNode),
    /// It was not, for this reason.
    Untraced(Untraced),
}

/// Builds the tree from the recursion's events.
struct Recorder<'a> {
    open: Vec<RayNode>,
    root: Option<RayNode>,
    /// The scene's materials, for the hits' names and indices.
    materials: &'a [Material],
}

impl Recorder<'_> {
    fn top_hit(&mut self) -> Option<&mut HitNode> {
        self.open.last_mut().and_then(|r| r.hit.as_deref_mut())
    }
}

impl Observer for Recorder<'_> {
    const ACTIVE: bool = true;
    const OCCLUDERS: bool = true;

    fn ray(&mut self, kind: RayKind, ray: &Ray, depth: u32, weight: Color) {
        self.open.push(RayNode {
            kind,
            origin: ray.origin,
            direction: ray.dir,
            depth,
            weight,
            hit: None,
            color: Color::ZERO,
        });
    }

    fn hit(&mut self, hit: &SurfaceHit, n: Vec3, colors: &SurfaceColors, texel: Option<Color>) {
        let (name, ior) = self
            .materials
            .get(hit.material as usize)
            .map_or((String::new(), 0.0), |m| (m.name.clone(), m.ior));
        let Some(ray) = self.open.last_mut() else {
            return;
        };
        ray.hit = Some(Box::new(HitNode {
            object: hit.object,
            t: hit.t,
            point: hit.p,
            normal: n,
            geometric_normal: hit.ng,
            front: ray.direction.dot(hit.ng) < 0.0,
            closed: hit.closed,
            material: hit.material,
            material_name: name,
            ior,
            colors: *colors,
            texel,
            emissive: Color::ZERO,
            ambient: Color::ZERO,
            lights: Vec::new(),
            reflected: Child::Untraced(Untraced::NoCoefficient),
            transmitted: Child::Untraced(Untraced::NoCoefficient),
        }));
    }

    fn local(&mut self, emissive: Color, ambient: Color) {
        if let Some(h) = self.top_hit() {
            h.emissive = emissive;
            h.ambient = ambient;
        }
    }

    fn light(&mut self, share: LightShare) {
        if let Some(h) = self.top_hit() {
            h.lights.push(share);
        }
    }

    fn untraced(&mut self, kind: RayKind, why: Untraced) {
        if let Some(h) = self.top_hit() {
            match kind {
                RayKind::Transmitted => h.transmitted = Child::Untraced(why),
                _ => h.reflected = Child::Untraced(why),
            }
        }
    }

    fn done(&mut self, color: Color) {
        let Some(mut node) = self.open.pop() else {
            return;
        };
        node.color = color;
        match self.top_hit() {
            Some(parent) => match node.kind {
                RayKind::Transmitted => parent.transmitted = Child::Traced(node),
                _ => parent.reflected = Child::Traced(node),
            },
            None => self.root = Some(node),
        }
    }
}

/// Explains pixel `(x, y)` of the image `scene` renders with `options`:
/// the same camera rays, sample offsets, generator and recursion as the
/// render, one sample after another.
pub(crate) fn explain_pixel(
    scene: &Scene,
    world: &World,
    options: &RenderOptions,
    x: u32,
    y: u32,
) -> Result<PixelExplanation, Error> {
    options.validate().map_err(Error::from_render)?;
    let (width, height) = (options.width, options.height);
    if x >= width || y >= height {
        return Err(Error::Render {
            message: format!("pixel {x},{y} is outside the {width}×{height} image"),
            notes: vec!["columns count from 0 at the left, rows from 0 at the top".into()],
        });
    }
    let camera = scene
        .camera
        .unwrap_or_else(|| mesh_view::auto_camera(world.bounds(), width as f64 / height as f64));
    let rays = CameraRays::new(&camera, width, height).map_err(Error::from_render)?;
    let tracer = Whitted::new(scene, world, options);
    let mut rng = Rng::for_pixel(x, y);
    let mut stats = RayStats::default();
    let mut occluders = Occluders::default();
    let mut sum = Color::ZERO;
    let mut samples = Vec::with_capacity(options.samples as usize);
    for k in 0..options.samples {
        let offset = stratified(k, options.samples, &mut rng);
        let ray = rays.ray(x, y, offset);
        let hit = world.intersect(&ray, f32::INFINITY);
        let mut recorder = Recorder {
            open: Vec::new(),
            root: None,
            materials: &scene.materials,
        };
        let mut st = PixelState {
            rng: &mut rng,
            stats: &mut stats,
            occluders: &mut occluders,
        };
        let depth = options.depth;
        let c = tracer.trace_observed(
            &ray,
            hit.as_ref(),
            RayKind::Camera,
            depth,
            Color::ONE,
            &mut st,
            &mut recorder,
        );
        sum += c;
        if let Some(root) = recorder.root {
            samples.push(SampleTree { offset, ray: root });
        }
    }
    // The render's arithmetic: the sum of the samples over their count.
    let color = sum / options.samples as f32;
    // NaN stores as 0, as `quantize` has it.
    let clamped = color
        .to_array()
        .map(|c| if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) });
    Ok(PixelExplanation {
        x,
        y,
        samples,
        color,
        clamped: Color::from_array(clamped),
        rgb8: color.to_array().map(quantize),
    })
}

//! The scene model: a tree of SDF nodes with materials, lights and a camera.

pub use super::blends::BlendKind;
use super::expr::Expr;
pub use super::shapes::ShapeKind;
pub use super::warps::WarpKind;

/// Where a value stands in a scene file: 1-based line and column (0 for values
/// made in Rust). Spans never affect equality, so a parsed scene equals the one
/// it was written from.
#[derive(Clone, Copy, Debug, Default, Eq)]
pub struct Span {
    /// 1-based line, 0 when not from a file.
    pub line: u32,
    /// 1-based column, 0 when not from a file.
    pub col: u32,
    /// The file: 0 the scene file itself, i the i-th file it included
    /// ([`Scene::included`]).
    pub file: u32,
}

impl PartialEq for Span {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// A scalar parameter: an expression (perhaps of `time`) and where it was written.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// The value.
    pub expr: Expr,
    /// Where it was written.
    pub span: Span,
}

impl Param {
    /// A constant.
    #[must_use]
    pub fn num(v: f64) -> Self {
        Self { expr: Expr::Num(v), span: Span::default() }
    }

    /// The value at `time`.
    #[must_use]
    pub fn at(&self, time: f64) -> f64 {
        self.expr.eval(time)
    }
}

impl From<f64> for Param {
    fn from(v: f64) -> Self {
        Self::num(v)
    }
}

impl From<f32> for Param {
    fn from(v: f32) -> Self {
        Self::num(f64::from(v))
    }
}

impl From<Expr> for Param {
    fn from(expr: Expr) -> Self {
        Self { expr, span: Span::default() }
    }
}

/// Three parameters (x, y, z).
pub type Vec3Param = [Param; 3];

/// Makes a constant [`Vec3Param`].
#[must_use]
pub fn vec3_param(v: [f64; 3]) -> Vec3Param {
    v.map(Param::num)
}

/// One step of a `matrix` node, applied to the object in the order listed
/// (object → world), as the lecture's row-vector product `S * R * T` reads.
#[derive(Clone, Debug, PartialEq)]
pub enum MatrixOp {
    /// Scale by (x, y, z).
    Scale(Vec3Param),
    /// Rotate by `angle` radians about `axis` (right-handed).
    Rotate {
        /// The axis (normalised on use).
        axis: Vec3Param,
        /// The angle in radians.
        angle: Param,
    },
    /// Translate by (x, y, z).
    Translate(Vec3Param),
    /// A general object → world matrix, 16 numbers row by row (column vectors).
    Rows(Box<[Param; 16]>),
}

/// What a node is.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// A primitive from the shape table ([`super::shapes::SHAPES`]).
    Shape(Shape),
    /// A height field: the block |x| ≤ size.x/2, |z| ≤ size.y/2, 0 ≤ y ≤ height
    /// below the terrain y = height·h(x, z), h bilinear between the samples of
    /// a height map (corner to corner over the block). A bound: the terrain's
    /// vertical distance divided by √(1 + L²), L its steepest slope, and the
    /// block's distance, the larger; at least 1/√(2 + L²) of the distance.
    HeightField {
        /// The image file the map came from, as written (relative to the scene
        /// file); empty for a map made in code or from `function`.
        image: String,
        /// The function of x and z the map was sampled from, if any, and
        /// the samples along x and z.
        function: Option<(Expr, [u32; 2])>,
        /// Where the file name was written, for its errors.
        image_span: Span,
        /// The samples, once loaded.
        map: Option<std::sync::Arc<HeightMap>>,
        /// Extent along x and z, each > 0.
        size: [Param; 2],
        /// Height of a sample of 1, > 0.
        height: Param,
    },
    /// A distance function written in GLSL by the scene's author, `float
    /// function(vec3 p)` in `source`, trusted to keep its surface inside the
    /// box `bounds` and to change by at most `lipschitz` per unit: its value is
    /// divided by that, and never less than the distance to the box. A bound;
    /// the renderer samples it against both claims before its first frame.
    Glsl {
        /// The file the source came from, as written (relative to the file
        /// that names it); empty for source given in code.
        file: String,
        /// Where the file name was written, for its errors.
        file_span: Span,
        /// The function's name.
        function: String,
        /// The GLSL source: the function and any helpers it calls.
        source: std::sync::Arc<str>,
        /// The box holding the surface: its lower corner, then its upper.
        bounds: Box<[Param; 6]>,
        /// How much the function's value changes per unit of distance, at most; > 0.
        lipschitz: Param,
    },
    /// A blend from the blend table ([`super::blends::BLENDS`]): intersection,
    /// difference and the smooth and pow blends, folding the children left to right.
    Blend {
        /// Which blend.
        kind: BlendKind,
        /// Its fields' numbers (`k`, or none).
        args: Vec<Param>,
        /// Children, folded left to right.
        children: Vec<Node>,
    },
    /// A warp from the warp table ([`super::warps::WARPS`]): the child at a
    /// moved point, its distance corrected, or both.
    Warp {
        /// Which warp.
        kind: WarpKind,
        /// Its fields' numbers, flattened in the order of its table entry's fields.
        args: Vec<Param>,
        /// What is warped.
        child: Box<Node>,
    },
    /// A general affine matrix; its inverse is applied to the point, as the
    /// lecture does, and the result divided by the inverse's largest singular
    /// value where that exceeds 1. Exact for rigid motions, a bound otherwise.
    Matrix {
        /// The steps, object → world in order.
        ops: Vec<MatrixOp>,
        /// What is transformed.
        child: Box<Node>,
    },
    /// The lecture's repetition by mod along each axis with a non-zero period,
    /// optionally a counted number of copies, and copies that differ by cell.
    /// A bound (exact where the own cell's copy is nearest).
    Repeat {
        /// Cell size per axis; 0 leaves the axis alone.
        period: Vec3Param,
        /// Counts, cell materials and sizes.
        options: RepeatOptions,
        /// What is repeated.
        child: Box<Node>,
    },
}

impl Kind {
    /// A union of `children` (the blend table's `union`).
    #[must_use]
    pub fn union(children: Vec<Node>) -> Self {
        Self::Blend { kind: BlendKind::Union, args: Vec::new(), children }
    }
}

/// A primitive: which one, and its fields' numbers flattened in the order of
/// its table entry's fields (a vector field gives its components).
#[derive(Clone, Debug, PartialEq)]
pub struct Shape {
    /// Which primitive.
    pub kind: ShapeKind,
    /// Its numbers, as many as its fields take ([`super::fields::count`]).
    pub args: Vec<Param>,
}

/// How a repetition's copies are counted and told apart. Copies are numbered
/// along each repeated axis: 0 … count − 1 from the negative end where counted,
/// and 0 at the origin (negative below it) where not.
#[derive(Clone, Debug, PartialEq)]
pub struct RepeatOptions {
    /// Copies per axis, centred on the origin; 0 repeats without end.
    pub count: [u32; 3],
    /// Materials the copies take in turn by the sum of their cell numbers
    /// (parts of the child that name their own material keep it); empty: the
    /// child's own.
    pub materials: Vec<String>,
    /// Each copy is scaled by a factor from `sizes[0]` to `sizes[1]` picked by
    /// a hash of its cell numbers (1 to 1: all alike).
    pub sizes: [f64; 2],
}

impl Default for RepeatOptions {
    fn default() -> Self {
        Self { count: [0; 3], materials: Vec::new(), sizes: [1.0, 1.0] }
    }
}

impl RepeatOptions {
    /// Whether this is the lecture's plain repetition: endless, all copies alike.
    #[must_use]
    pub fn is_plain(&self) -> bool {
        self.count == [0; 3] && self.materials.is_empty() && self.sizes == [1.0, 1.0]
    }
}

/// A node of the scene tree.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// What it is.
    pub kind: Kind,
    /// The material of this subtree (by name), unless a descendant sets another.
    pub material: Option<String>,
    /// Where the node was written.
    pub span: Span,
}

/// The children of a node kind, by reference (`iter`, `as_ref`) or to change
/// (`iter_mut`, `as_mut`): one list of which kinds have children for both.
macro_rules! children_of {
    ($kind:expr, $iter:ident, $as:ident) => {
        match $kind {
            Kind::Shape(_) | Kind::Glsl { .. } | Kind::HeightField { .. } => Vec::new(),
            Kind::Blend { children, .. } => children.$iter().collect(),
            Kind::Warp { child, .. } | Kind::Matrix { child, .. } | Kind::Repeat { child, .. } => {
                vec![child.$as()]
            }
        }
    };
}

impl Node {
    /// A node of `kind`, with no material and no span.
    #[must_use]
    pub fn new(kind: Kind) -> Self {
        Self { kind, material: None, span: Span::default() }
    }

    /// The node's children.
    #[must_use]
    pub fn children(&self) -> Vec<&Node> {
        children_of!(&self.kind, iter, as_ref)
    }

    /// The node's children, to change them.
    pub fn children_mut(&mut self) -> Vec<&mut Node> {
        children_of!(&mut self.kind, iter_mut, as_mut)
    }

    /// A node below this one more than `limit` levels down, if any (this node
    /// is level 1; depth first, the first such node met). Walks without recursion, so a tree too
    /// deep for the passes that recurse (lowering, code generation, the
    /// evaluators) is found before it overflows their stack.
    #[must_use]
    pub fn deeper_than(&self, limit: usize) -> Option<&Node> {
        let mut stack = vec![(self, 1)];
        while let Some((node, depth)) = stack.pop() {
            if depth > limit {
                return Some(node);
            }
            stack.extend(node.children().into_iter().map(|c| (c, depth + 1)));
        }
        None
    }

    /// Whether the node's value is an exact distance or only a bound, given
    /// exact children (the label each GLSL function's comment states too).
    #[must_use]
    pub fn label(&self) -> super::sdf::Label {
        use super::sdf::Label::Bound;
        match &self.kind {
            Kind::Shape(s) => s.kind.def().label,
            Kind::Warp { kind, .. } => kind.def().label,
            Kind::Blend { kind, .. } => kind.def().label,
            Kind::Matrix { .. } | Kind::HeightField { .. } | Kind::Glsl { .. } | Kind::Repeat { .. } => Bound,
        }
    }

    /// The GLSL library functions this node's code calls.
    #[must_use]
    pub fn glsl_functions(&self) -> &'static [&'static str] {
        match &self.kind {
            Kind::Shape(s) => s.kind.def().glsl,
            Kind::Warp { kind, .. } => kind.def().glsl,
            Kind::Blend { kind, .. } => kind.def().glsl,
            Kind::Glsl { .. } => &["sd_box"],
            Kind::HeightField { .. } => &["sd_height_field", "sd_box"],
            Kind::Matrix { .. } => &["p_matrix"],
            Kind::Repeat { options, .. } if !options.is_plain() => &["p_repeat_count", "op_repeat_bound"],
            Kind::Repeat { .. } => &["p_repeat", "op_repeat_bound"],
        }
    }

    /// The name of the node kind in scene files.
    #[must_use]
    pub fn kind_name(&self) -> &'static str {
        match &self.kind {
            Kind::Shape(s) => s.kind.def().name,
            Kind::Warp { kind, .. } => kind.def().name,
            Kind::Blend { kind, .. } => kind.def().name,
            Kind::Glsl { .. } => "glsl",
            Kind::HeightField { .. } => "height_field",
            Kind::Matrix { .. } => "matrix",
            Kind::Repeat { .. } => "repeat",
        }
    }
}

/// A surface material.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Name nodes refer to it by.
    pub name: String,
    /// Linear base colour.
    pub color: [f64; 3],
    /// Weight of the Blinn-Phong highlight, 0..=1.
    pub specular: f64,
    /// Where it was written.
    pub span: Span,
}

/// A point or directional light.
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// Position of a point light, or the direction towards a directional one.
    pub position: [f64; 3],
    /// A directional light (at infinity, in direction `position`).
    pub directional: bool,
    /// Linear colour.
    pub color: [f64; 3],
    /// Intensity multiplier.
    pub intensity: f64,
    /// The lecture's soft-shadow k in kd = min(kd, k·d/t).
    pub shadow_k: f64,
    /// Where it was written.
    pub span: Span,
}

/// The camera a scene suggests.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraSpec {
    /// Eye position.
    pub eye: [f64; 3],
    /// Point at the picture's centre.
    pub look_at: [f64; 3],
    /// Up direction.
    pub up: [f64; 3],
    /// Vertical field of view, degrees.
    pub fov: f64,
    /// Where it was written.
    pub span: Span,
}

impl Default for CameraSpec {
    fn default() -> Self {
        Self {
            eye: [0.0, 2.0, 8.0],
            look_at: [0.0; 3],
            up: [0.0, 1.0, 0.0],
            fov: 45.0,
            span: Span::default(),
        }
    }
}

/// Distance fog: colour = mix(fog, colour, exp(−density·t)).
#[derive(Clone, Debug, PartialEq)]
pub struct Fog {
    /// Linear fog colour.
    pub color: [f64; 3],
    /// Density per unit distance, > 0.
    pub density: f64,
}

/// The most lights a scene holds: the renderer keeps them in a uniform buffer
/// (12 KiB, within the 16 KiB every Vulkan device allows), which llvmpipe
/// reads far faster than a storage buffer. Mirrors `MAX_LIGHTS` in
/// glsl/include/lights.glsl.
pub const MAX_LIGHTS: usize = crate::contract::MAX_LIGHTS as usize;

/// A whole scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Default camera.
    pub camera: CameraSpec,
    /// Point and directional lights, at most [`MAX_LIGHTS`].
    pub lights: Vec<Light>,
    /// Materials; the first is the default for nodes that name none.
    pub materials: Vec<Material>,
    /// Linear colour of a ray that hits nothing.
    pub sky: [f64; 3],
    /// Linear ambient light.
    pub ambient: [f64; 3],
    /// Optional distance fog.
    pub fog: Option<Fog>,
    /// The far distance (`far distance=…`): a ray that passes it is a miss.
    pub max_dist: Option<f64>,
    /// The distance field.
    pub root: Node,
    /// The `param` items, in order: each one's value is already in place
    /// wherever its name was used.
    pub params: Vec<SceneParam>,
    /// The files `include` read (for a watch), which never affect equality.
    pub included: Included,
}

/// The files a scene file included, canonical, each once. Like a [`Span`]
/// it is provenance: two scenes that differ only in it are equal.
#[derive(Clone, Debug, Default, Eq)]
pub struct Included(pub Vec<std::path::PathBuf>);

impl PartialEq for Included {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Included {
    /// The name errors give the file of `span`: `file` (the scene file) or the
    /// included file it came from.
    #[must_use]
    pub fn name(&self, span: Span, file: &str) -> String {
        match span.file.checked_sub(1).and_then(|i| self.0.get(i as usize)) {
            Some(path) => path.display().to_string(),
            None => file.to_owned(),
        }
    }
}

/// A named number of a scene file (`param name=radius value=0.5 min=0 max=2`),
/// which `-D radius=0.8` (a `parse_with` override) may set within its range.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneParam {
    /// The name expressions use.
    pub name: String,
    /// The value in use: the file's, or the override's.
    pub value: f64,
    /// The smallest value allowed.
    pub min: f64,
    /// The largest value allowed.
    pub max: f64,
    /// Where the item was written.
    pub span: Span,
}

/// The light a scene gets when it names none.
#[must_use]
pub fn default_light() -> Light {
    Light {
        position: [4.0, 8.0, 6.0],
        directional: false,
        color: [1.0, 0.96, 0.9],
        intensity: 1.0,
        shadow_k: 16.0,
        span: Span::default(),
    }
}

/// The material a scene gets when it names none.
#[must_use]
pub fn default_material() -> Material {
    Material { name: "default".into(), color: [0.6, 0.6, 0.6], specular: 0.0, span: Span::default() }
}

impl Scene {
    /// A scene of `root` with the default camera, one default light and one
    /// default grey material.
    #[must_use]
    pub fn new(root: Node) -> Self {
        Self {
            camera: CameraSpec::default(),
            lights: vec![default_light()],
            materials: vec![default_material()],
            sky: [0.35, 0.5, 0.75],
            ambient: [0.08, 0.09, 0.11],
            fog: None,
            max_dist: None,
            root,
            params: Vec::new(),
            included: Included::default(),
        }
    }

    /// Sets the camera.
    #[must_use]
    pub fn with_camera(mut self, eye: [f64; 3], look_at: [f64; 3], fov: f64) -> Self {
        self.camera = CameraSpec { eye, look_at, up: [0.0, 1.0, 0.0], fov, span: Span::default() };
        self
    }

    /// Replaces the lights with one point light.
    #[must_use]
    pub fn with_light(mut self, position: [f64; 3], shadow_k: f64) -> Self {
        self.lights = vec![Light { position, shadow_k, ..default_light() }];
        self
    }

    /// Adds a directional light shining from `direction` (towards the light).
    #[must_use]
    pub fn with_directional_light(mut self, direction: [f64; 3], intensity: f64, shadow_k: f64) -> Self {
        self.lights.push(Light {
            position: direction,
            directional: true,
            intensity,
            shadow_k,
            ..default_light()
        });
        self
    }

    /// Adds distance fog.
    #[must_use]
    pub fn with_fog(mut self, color: [f64; 3], density: f64) -> Self {
        self.fog = Some(Fog { color, density });
        self
    }

    /// Sets the far distance: a ray that passes it is a miss.
    #[must_use]
    pub fn with_max_dist(mut self, distance: f64) -> Self {
        self.max_dist = Some(distance);
        self
    }

    /// Adds (or replaces) a material.
    #[must_use]
    pub fn with_material(mut self, name: &str, color: [f64; 3], specular: f64) -> Self {
        let m = Material { name: name.to_owned(), color, specular, span: Span::default() };
        match self.materials.iter_mut().find(|x| x.name == name) {
            Some(x) => *x = m,
            None => self.materials.push(m),
        }
        self
    }

    /// Index of the material called `name`.
    #[must_use]
    pub fn material_index(&self, name: &str) -> Option<usize> {
        self.materials.iter().position(|m| m.name == name)
    }
}

/// A grid of heights in [0, 1]: `width` samples along x by `depth` along z,
/// row by row (z outer), spread corner to corner over a height field's block.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightMap {
    /// Samples along x, ≥ 2.
    pub width: u32,
    /// Samples along z, ≥ 2.
    pub depth: u32,
    /// `width × depth` heights in [0, 1].
    pub heights: Vec<f32>,
}

impl super::sdf::Heights for HeightMap {
    fn size(&self) -> (u32, u32) {
        (self.width, self.depth)
    }

    fn at(&self, i: u32, j: u32) -> f64 {
        HeightMap::at(self, i, j)
    }
}

impl HeightMap {
    /// The largest maps accepted, per side.
    pub const MAX_SIDE: u32 = 4096;

    /// A map of `width × depth` samples from `h(u, v)` at u, v in [0, 1]
    /// (clamped to [0, 1]).
    ///
    /// # Errors
    /// Fewer than 2 or more than [`Self::MAX_SIDE`] samples along a side.
    pub fn from_fn(width: u32, depth: u32, h: impl Fn(f64, f64) -> f64) -> Result<Self, String> {
        let mut heights = Vec::with_capacity(width as usize * depth as usize);
        for j in 0..depth {
            for i in 0..width {
                let (u, v) =
                    (f64::from(i) / f64::from(width.max(2) - 1), f64::from(j) / f64::from(depth.max(2) - 1));
                #[allow(clippy::cast_possible_truncation)]
                heights.push(h(u, v).clamp(0.0, 1.0) as f32);
            }
        }
        Self::new(width, depth, heights)
    }

    /// Whether a map may have `width × depth` samples.
    ///
    /// # Errors
    /// A side of fewer than 2 or more than [`Self::MAX_SIDE`] samples.
    pub fn check_sides(width: u32, depth: u32) -> Result<(), String> {
        let sides = 2..=Self::MAX_SIDE;
        if sides.contains(&width) && sides.contains(&depth) {
            Ok(())
        } else {
            Err(format!("a height map needs 2 to {} samples a side, found {width} × {depth}", Self::MAX_SIDE))
        }
    }

    /// A map from its samples.
    ///
    /// # Errors
    /// A side of fewer than 2 or more than [`Self::MAX_SIDE`] samples, a sample
    /// count other than width × depth, or a sample outside [0, 1].
    pub fn new(width: u32, depth: u32, heights: Vec<f32>) -> Result<Self, String> {
        Self::check_sides(width, depth)?;
        if heights.len() != width as usize * depth as usize {
            return Err(format!("{} heights for a {width} × {depth} map", heights.len()));
        }
        if let Some(h) = heights.iter().find(|h| !(0.0..=1.0).contains(*h)) {
            return Err(format!("a height map's samples lie in [0, 1], found {h}"));
        }
        Ok(Self { width, depth, heights })
    }

    /// The sample at column i (x), row j (z).
    #[must_use]
    pub fn at(&self, i: u32, j: u32) -> f64 {
        f64::from(self.heights[(j * self.width + i) as usize])
    }

    /// The largest change between neighbouring samples along x and along z.
    #[must_use]
    pub fn steepest_steps(&self) -> (f64, f64) {
        let (mut x, mut z) = (0.0_f64, 0.0_f64);
        for j in 0..self.depth {
            for i in 0..self.width {
                if i + 1 < self.width {
                    x = x.max((self.at(i + 1, j) - self.at(i, j)).abs());
                }
                if j + 1 < self.depth {
                    z = z.max((self.at(i, j + 1) - self.at(i, j)).abs());
                }
            }
        }
        (x, z)
    }
}

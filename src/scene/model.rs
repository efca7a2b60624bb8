//! The scene model: a tree of SDF nodes with materials, lights and a camera.

pub use super::blends::BlendKind;
pub use super::height_map::HeightMap;
pub use super::kinds::glsl::Glsl;
pub use super::kinds::height_field::HeightField;
pub use super::kinds::matrix::MatrixOp;
pub use super::kinds::repeat::RepeatOptions;
use super::kinds::{glsl, height_field, matrix, repeat};
pub use super::param::{vec3_param, Param, Span, Vec3Param};
pub use super::shapes::ShapeKind;
pub use super::warps::WarpKind;

/// What a node is.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// A primitive from the shape table ([`super::shapes::SHAPES`]).
    Shape(Shape),
    /// A terrain over a block from a height map ([`super::kinds::height_field`]).
    HeightField(HeightField),
    /// A distance function `float function(vec3 p)` written in GLSL by the
    /// scene's author ([`super::kinds::glsl`]).
    Glsl(Glsl),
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
    /// A general affine matrix from a block of steps ([`super::kinds::matrix`]).
    Matrix {
        /// The steps, object → world in order.
        ops: Vec<MatrixOp>,
        /// What is transformed.
        child: Box<Node>,
    },
    /// The lecture's repetition by mod, counted or endless, its copies alike
    /// or differing by cell ([`super::kinds::repeat`]).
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
            Kind::Shape(_) | Kind::Glsl(_) | Kind::HeightField(_) => Vec::new(),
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
        match &self.kind {
            Kind::Shape(s) => s.kind.def().label,
            Kind::Warp { kind, .. } => kind.def().label,
            Kind::Blend { kind, .. } => kind.def().label,
            Kind::Glsl(_) => glsl::LABEL,
            Kind::HeightField(_) => height_field::LABEL,
            Kind::Matrix { .. } => matrix::LABEL,
            Kind::Repeat { .. } => repeat::LABEL,
        }
    }

    /// The GLSL library functions this node's code calls.
    #[must_use]
    pub fn glsl_functions(&self) -> &'static [&'static str] {
        match &self.kind {
            Kind::Shape(s) => s.kind.def().glsl,
            Kind::Warp { kind, .. } => kind.def().glsl,
            Kind::Blend { kind, .. } => kind.def().glsl,
            Kind::Glsl(_) => glsl::GLSL,
            Kind::HeightField(_) => height_field::GLSL,
            Kind::Matrix { .. } => matrix::GLSL,
            Kind::Repeat { options, .. } => repeat::glsl_functions(options),
        }
    }

    /// The name of the node kind in scene files.
    #[must_use]
    pub fn kind_name(&self) -> &'static str {
        match &self.kind {
            Kind::Shape(s) => s.kind.def().name,
            Kind::Warp { kind, .. } => kind.def().name,
            Kind::Blend { kind, .. } => kind.def().name,
            Kind::Glsl(_) => glsl::NAME,
            Kind::HeightField(_) => height_field::NAME,
            Kind::Matrix { .. } => matrix::NAME,
            Kind::Repeat { .. } => repeat::NAME,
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

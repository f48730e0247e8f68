//! The syntax tree of a `.mech` file: plain data, a span on every node.
//!
//! Stage: syntax. Imports only `source`. Numbers keep the text of their unit
//! (`"5 mm"` is `5.0` with unit `mm`); units are resolved by `check`.
//! Property names and value kinds are *not* validated here: the checker does
//! that so it can report every problem at once.

use crate::source::Span;

/// A name as written, with its span.
#[derive(Debug, Clone)]
pub struct Ident {
    /// The text.
    pub name: String,
    /// Where.
    pub span: Span,
}

impl PartialEq for Ident {
    fn eq(&self, other: &Self) -> bool {
        // Spans are intentionally omitted so trees compare across edits.
        self.name == other.name
    }
}

/// A whole file.
#[derive(Debug, Clone, PartialEq)]
pub struct File {
    /// The `mechanism` name.
    pub name: Ident,
    /// The optional title string.
    pub title: Option<String>,
    /// Declarations in source order.
    pub items: Vec<Item>,
}

/// A top-level declaration.
#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    /// `library NAME = "file.yaml"`.
    Library {
        /// Namespace name.
        name: Ident,
        /// File name as written.
        path: String,
        /// Span of the string.
        path_span: Span,
        /// Whole declaration.
        span: Span,
    },
    /// `material NAME ...`.
    Material {
        /// Name.
        name: Ident,
        /// `= path` base material, if any.
        base: Option<Path>,
        /// Property block (overrides when `base` is set).
        props: Vec<Property>,
        /// Whole declaration.
        span: Span,
    },
    /// `section NAME = shape(...)`.
    Section {
        /// Name.
        name: Ident,
        /// The shape call.
        shape: Call,
        /// Whole declaration.
        span: Span,
    },
    /// `link NAME { ... }`.
    Link {
        /// Name.
        name: Ident,
        /// Properties.
        props: Vec<Property>,
        /// Whole declaration.
        span: Span,
    },
    /// `joint NAME = kind(ends) [at (x, y)]`.
    Joint {
        /// Name.
        name: Ident,
        /// `pin(...)` or `clamp(...)`.
        kind: Call,
        /// Optional position.
        at: Option<Vector>,
        /// Whole declaration.
        span: Span,
    },
    /// `ground NAME = kind options`.
    Ground {
        /// Name.
        name: Ident,
        /// `revolute`, `clamp`, `slider`.
        kind: Ident,
        /// Options in source order.
        opts: Vec<GroundOpt>,
        /// Whole declaration.
        span: Span,
    },
    /// `input NAME = load`.
    Input(LoadDecl),
    /// `gravity = (gx, gy)`.
    Gravity {
        /// The vector.
        value: Vector,
        /// Whole declaration.
        span: Span,
    },
    /// `initial ...`.
    Initial(Initial),
    /// `path { ... }`: a quasi-static equilibrium path.
    Path(PathDecl),
    /// `simulate { ... }`.
    Simulate {
        /// Properties.
        props: Vec<Property>,
        /// Span of the `simulate` keyword.
        keyword: Span,
        /// Whole declaration.
        span: Span,
    },
    /// `probe NAME = kind(target)` or `probe NAME = energy`.
    Probe {
        /// Name.
        name: Ident,
        /// What it measures.
        what: Call,
        /// Whole declaration.
        span: Span,
    },
    /// `param NAME = VALUE`: a named quantity, substituted by `check`.
    Param {
        /// Name.
        name: Ident,
        /// The value as written (a number followed by an earlier
        /// parameter's name scales that parameter).
        value: Quantity,
        /// Whole declaration.
        span: Span,
    },
}

/// An option of a ground joint.
#[derive(Debug, Clone, PartialEq)]
pub enum GroundOpt {
    /// `holds a.start, b.end`.
    Holds(Vec<Path>, Span),
    /// `at (x, y)`.
    At(Vector, Span),
    /// `angle q`.
    Angle(Quantity, Span),
    /// `along x | y | q`.
    Along(Along, Span),
    /// `through (x, y)`.
    Through(Vector, Span),
    /// `rotation = profile`.
    Rotation(Value, Span),
    /// `clamped`.
    Clamped(Span),
}

impl GroundOpt {
    /// The option's span.
    pub fn span(&self) -> Span {
        match self {
            GroundOpt::Holds(_, s)
            | GroundOpt::At(_, s)
            | GroundOpt::Angle(_, s)
            | GroundOpt::Along(_, s)
            | GroundOpt::Through(_, s)
            | GroundOpt::Rotation(_, s)
            | GroundOpt::Clamped(s) => *s,
        }
    }
}

/// A slider direction.
#[derive(Debug, Clone, PartialEq)]
pub enum Along {
    /// A named axis (`x`, `y`) or another word (checked).
    Axis(Ident),
    /// An angle.
    Angle(Quantity),
}

/// `NAME = torque ...` or `NAME = force ...`.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadDecl {
    /// Name.
    pub name: Ident,
    /// What it is.
    pub spec: LoadSpec,
    /// Whole declaration.
    pub span: Span,
}

/// The body of a load.
#[derive(Debug, Clone, PartialEq)]
pub enum LoadSpec {
    /// `torque on LINK at JOINT [against LINK] = value`.
    Torque {
        /// Driven link.
        on: Ident,
        /// Joint.
        at: Ident,
        /// Reaction link.
        against: Option<Ident>,
        /// The profile.
        value: Value,
    },
    /// `force on LINK.END = (fx, fy)`.
    Force {
        /// The loaded end.
        on: Path,
        /// Components.
        value: Vector,
    },
    /// `moment on LINK.END = value`: a couple on one link end.
    Moment {
        /// The loaded end.
        on: Path,
        /// The profile.
        value: Value,
    },
}

/// The `initial` declaration.
#[derive(Debug, Clone, PartialEq)]
pub enum Initial {
    /// `initial straight`.
    Straight(Span),
    /// `initial static { ... }`.
    Static {
        /// Preloads.
        loads: Vec<LoadDecl>,
        /// `find` statements.
        finds: Vec<FindStmt>,
        /// Whole declaration.
        span: Span,
    },
}

impl Initial {
    /// The declaration's span.
    pub fn span(&self) -> Span {
        match self {
            Initial::Straight(s) | Initial::Static { span: s, .. } => *s,
        }
    }
}

/// `path { ... }`.
#[derive(Debug, Clone, PartialEq)]
pub struct PathDecl {
    /// Loads held along the path (one holds the swept unknown of `vary`).
    pub loads: Vec<LoadDecl>,
    /// `vary` and `drive` statements (exactly one is valid).
    pub controls: Vec<PathControl>,
    /// `key = value` settings.
    pub props: Vec<Property>,
    /// Span of the `path` keyword.
    pub keyword: Span,
    /// Whole declaration.
    pub span: Span,
}

/// What a path prescribes.
#[derive(Debug, Clone, PartialEq)]
pub enum PathControl {
    /// `vary P from A to B`.
    Vary {
        /// The swept unknown (a name written in place of a load value).
        unknown: Ident,
        /// Start value.
        from: Quantity,
        /// End value.
        to: Quantity,
        /// Whole statement.
        span: Span,
    },
    /// `drive LINK.END.COORD from A to B`.
    Drive {
        /// The driven coordinate, e.g. `blade.end.y`.
        target: Path,
        /// Start value.
        from: Quantity,
        /// End value.
        to: Quantity,
        /// Whole statement.
        span: Span,
    },
}

/// `find P [from q] such that path = q`.
#[derive(Debug, Clone, PartialEq)]
pub struct FindStmt {
    /// The unknown.
    pub unknown: Ident,
    /// First guess.
    pub guess: Option<Quantity>,
    /// The point coordinate, e.g. `rod.end.y`.
    pub target: Path,
    /// Target value.
    pub value: Quantity,
    /// Whole statement.
    pub span: Span,
}

/// `key = value`.
#[derive(Debug, Clone, PartialEq)]
pub struct Property {
    /// Key.
    pub key: Ident,
    /// Value.
    pub value: Value,
    /// Whole property.
    pub span: Span,
}

/// A number with its optional unit.
#[derive(Debug, Clone)]
pub struct Quantity {
    /// The number (sign and ratio applied), in the written unit.
    pub value: f64,
    /// The unit as written, with its span.
    pub unit: Option<(String, Span)>,
    /// Whole quantity.
    pub span: Span,
}

impl PartialEq for Quantity {
    fn eq(&self, other: &Self) -> bool {
        self.value.to_bits() == other.value.to_bits()
            && self.unit.as_ref().map(|u| &u.0) == other.unit.as_ref().map(|u| &u.0)
    }
}

/// One step of a [`Path`].
#[derive(Debug, Clone, PartialEq)]
pub enum PathPart {
    /// `.name` (or the first name).
    Name(Ident),
    /// `[u = q]`.
    AtU(Quantity, Span),
}

/// `a.b[u = 0.3].c`.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    /// Parts, the first always a name.
    pub parts: Vec<PathPart>,
    /// Whole path.
    pub span: Span,
}

impl Path {
    /// The first name.
    pub fn head(&self) -> Option<&Ident> {
        match self.parts.first() {
            Some(PathPart::Name(i)) => Some(i),
            _ => None,
        }
    }
}

/// `name(args)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Call {
    /// Function name.
    pub name: Ident,
    /// Arguments.
    pub args: Vec<Arg>,
    /// Whole call.
    pub span: Span,
}

/// One argument of a call.
#[derive(Debug, Clone, PartialEq)]
pub struct Arg {
    /// `key =` if named.
    pub key: Option<Ident>,
    /// Value.
    pub value: Value,
    /// Whole argument.
    pub span: Span,
}

/// `(a, b)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Vector {
    /// First component.
    pub x: Box<Value>,
    /// Second component.
    pub y: Box<Value>,
    /// Whole vector.
    pub span: Span,
}

/// A value with its span.
#[derive(Debug, Clone, PartialEq)]
pub struct Value {
    /// What it is.
    pub kind: ValueKind,
    /// Where.
    pub span: Span,
}

/// The kinds of values.
#[derive(Debug, Clone, PartialEq)]
pub enum ValueKind {
    /// `200 GPa`.
    Quantity(Quantity),
    /// `steel`, `library.steel { E = ... }`, `rod.end`.
    Path(Path, Option<Vec<Property>>),
    /// `rect(width = ..., ...)`.
    Call(Call),
    /// `(a, b)`.
    Vector(Vector),
    /// `"text"`.
    Str(String),
    /// `piecewise(t [s]) [N*m] { ... }`.
    Piecewise(ProfileHead, Vec<Piece>),
    /// `formula(t [s]) [rad] { ... }`.
    Formula(ProfileHead, Expr),
    /// `table { t: v, ... }`.
    Table(Vec<(Quantity, Quantity)>),
}

/// `(t [s]) [N*m]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileHead {
    /// Unit of `t`, with span.
    pub time_unit: (String, Span),
    /// Unit of the value, with span.
    pub value_unit: (String, Span),
}

/// `a <= t < b : expr`.
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    /// Lower bound (inclusive), in the head's time unit.
    pub from: f64,
    /// Upper bound (exclusive), or open.
    pub to: Option<f64>,
    /// The value expression.
    pub value: Expr,
    /// Span of the bounds `a <= t < b`.
    pub bounds_span: Span,
    /// Whole piece.
    pub span: Span,
}

/// An expression in `t` with spans.
#[derive(Debug, Clone, PartialEq)]
pub struct Expr {
    /// Node.
    pub kind: ExprKind,
    /// Where.
    pub span: Span,
}

/// Expression nodes.
#[derive(Debug, Clone, PartialEq)]
pub enum ExprKind {
    /// A number.
    Num(f64),
    /// `t`.
    T,
    /// `-a`.
    Neg(Box<Expr>),
    /// Binary operation.
    Bin(BinOp, Box<Expr>, Box<Expr>),
    /// `f(a)`.
    Call(String, Box<Expr>),
    /// A name: a `param`, replaced by its number in the profile's units
    /// before the passes read the tree (`check::params`).
    Param(String),
}

/// Binary operators.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BinOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*` or juxtaposition
    Mul,
    /// `/`
    Div,
    /// `^`
    Pow,
}

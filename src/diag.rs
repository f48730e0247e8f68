//! User-facing diagnostics of the front end (miette).
//!
//! Stage: shared by `syntax` and `check`. Errors carry only spans; the source
//! text is attached once, by [`Diagnostics`]. Every variant has a code
//! `cmech::<stage>::<name>`, a label on the offending text and, where there is
//! advice, a help line.
//!
//! Plain types only: this module imports `source` and miette, never `check`
//! or `syntax`. The passes build the variants where they raise them (the
//! parser, `check::values::Sink` helpers, the `check::lower` rooms), so the
//! front end has no import circle.

use crate::source::{SourceFile, Span};
use miette::{Diagnostic, LabeledSpan, NamedSource};
use std::sync::Arc;

/// One problem in a `.mech` file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error, Diagnostic)]
pub enum MechError {
    /// The text does not follow the grammar.
    #[error("{message}")]
    #[diagnostic(
        code("cmech::syntax::error"),
        help("see docs/language.md for the shape of each declaration")
    )]
    Syntax {
        /// Plain-words message ("expected `{`").
        message: String,
        /// Where.
        #[label("here")]
        at: Span,
    },
    /// A name that is not declared.
    #[error("unknown {kind} `{name}`")]
    #[diagnostic(code("cmech::check::unknown_name"))]
    UnknownName {
        /// What kind of thing ("material", "link", ...).
        kind: String,
        /// The name as written.
        name: String,
        /// Where.
        #[label("not declared")]
        at: Span,
        /// "did you mean ..." or the list of known names.
        #[help]
        help: Option<String>,
    },
    /// A name declared twice.
    #[error("{kind} `{name}` is declared twice")]
    #[diagnostic(code("cmech::check::duplicate_name"))]
    DuplicateName {
        /// What kind of thing.
        kind: String,
        /// The name.
        name: String,
        /// The second declaration.
        #[label(primary, "declared again here")]
        at: Span,
        /// The first declaration.
        #[label("first declared here")]
        first: Span,
        /// "rename one of them" or "remove one of them".
        #[help]
        help: Option<String>,
    },
    /// A quantity of the wrong dimension.
    #[error("{message}")]
    #[diagnostic(code("cmech::check::wrong_dimension"))]
    WrongDimension {
        /// "expected a pressure, found a length (`mm`)".
        message: String,
        /// What the unit is ("a length").
        found: String,
        /// The unit.
        #[label("this is {found}")]
        at: Span,
        /// A unit to use instead.
        #[help]
        help: Option<String>,
    },
    /// A dimensional number written without a unit.
    #[error("missing unit: expected {expected}")]
    #[diagnostic(code("cmech::check::missing_unit"))]
    MissingUnit {
        /// "a pressure".
        expected: String,
        /// The number.
        #[label("this number has no unit")]
        at: Span,
        /// Example with a unit.
        #[help]
        help: Option<String>,
    },
    /// Unit text that is not a unit.
    #[error("{message}")]
    #[diagnostic(code("cmech::check::unknown_unit"))]
    UnknownUnit {
        /// From the unit parser.
        message: String,
        /// The unit.
        #[label("not a unit")]
        at: Span,
        /// Suggestion.
        #[help]
        help: Option<String>,
    },
    /// A required property is missing.
    #[error("{owner} has no `{property}`")]
    #[diagnostic(code("cmech::check::missing_property"))]
    MissingProperty {
        /// What lacks it ("link `crank`").
        owner: String,
        /// The property.
        property: String,
        /// The declaration.
        #[label("`{property}` is required here")]
        at: Span,
        /// Example.
        #[help]
        help: Option<String>,
    },
    /// A property name that does not exist for this declaration.
    #[error("unknown property `{property}` of {owner}")]
    #[diagnostic(code("cmech::check::unknown_property"))]
    UnknownProperty {
        /// The name as written.
        property: String,
        /// What it was given to ("a link").
        owner: String,
        /// Where.
        #[label("not a property of {owner}")]
        at: Span,
        /// "did you mean" or the list of properties.
        #[help]
        help: Option<String>,
    },
    /// A value of the wrong kind (a number where a section is expected, ...).
    #[error("{message}")]
    #[diagnostic(code("cmech::check::wrong_value"))]
    WrongValue {
        /// What was expected and found.
        message: String,
        /// The value.
        #[label("{label}")]
        at: Span,
        /// Label text.
        label: String,
        /// How to write it.
        #[help]
        help: Option<String>,
    },
    /// A value outside its valid range.
    #[error("{message}")]
    #[diagnostic(code("cmech::check::out_of_range"))]
    OutOfRange {
        /// What is wrong.
        message: String,
        /// The value.
        #[label("{label}")]
        at: Span,
        /// Label text.
        label: String,
        /// Typical values or the valid range.
        #[help]
        help: Option<String>,
    },
    /// The simulated duration is shorter than one step.
    #[error("the duration ({duration}) is shorter than one step ({step})")]
    #[diagnostic(
        code("cmech::check::duration_shorter_than_step"),
        help("make `duration` at least one `step`, or the step smaller")
    )]
    DurationShorterThanStep {
        /// Duration as written.
        duration: String,
        /// Step as written.
        step: String,
        /// The duration.
        #[label(primary, "duration")]
        at: Span,
        /// The step.
        #[label("step")]
        step_at: Span,
    },
    /// Newmark parameters outside the unconditionally stable range (warning).
    #[error("newmark(a1 = {a1}, a2 = {a2}) is not unconditionally stable")]
    #[diagnostic(
        code("cmech::check::newmark_unstable"),
        severity(Warning),
        help(
            "unconditional stability needs a2 ≥ a1 ≥ 1/2 (a1 = γ, a2 = 2β); \
             `newmark(a1 = 1/2, a2 = 1/2)` is the trapezoidal rule"
        )
    )]
    NewmarkUnstable {
        /// `a1 = γ`.
        a1: String,
        /// `a2 = 2β`.
        a2: String,
        /// The scheme.
        #[label("may blow up for large time steps")]
        at: Span,
    },
    /// A link end held by two joints.
    #[error("`{end}` is held by two joints")]
    #[diagnostic(
        code("cmech::check::end_in_two_joints"),
        help(
            "a link end belongs to at most one joint; list every link of a junction in one joint"
        )
    )]
    EndInTwoJoints {
        /// `link.end`.
        end: String,
        /// Second use.
        #[label(primary, "held again here")]
        at: Span,
        /// First use.
        #[label("first held here")]
        first: Span,
    },
    /// A link with no end in any joint.
    #[error("link `{link}` is connected to nothing")]
    #[diagnostic(
        code("cmech::check::unconnected_link"),
        help("hold one of its ends in a joint, e.g. `ground base = clamp at (0 m, 0 m) holds {link}.start`")
    )]
    UnconnectedLink {
        /// The link.
        link: String,
        /// Its declaration.
        #[label("no joint holds either end")]
        at: Span,
    },
    /// No joint to ground.
    #[error("mechanism `{name}` has no joint to ground")]
    #[diagnostic(
        code("cmech::check::no_ground"),
        help(
            "add a `ground` joint, e.g. `ground base = revolute at (0 m, 0 m) holds crank.start`"
        )
    )]
    NoGround {
        /// The mechanism name.
        name: String,
        /// The mechanism line.
        #[label("nothing here is fixed to the ground")]
        at: Span,
    },
    /// A closed chain that does not close as assembled.
    #[error("{message}")]
    #[diagnostic(code("cmech::check::chain_not_closed"))]
    ChainNotClosed {
        /// Says by how much.
        message: String,
        /// The link that does not fit.
        #[label(primary, "{label}")]
        at: Span,
        /// Label text.
        label: String,
        /// The joints involved.
        #[label(collection)]
        joints: Vec<LabeledSpan>,
        /// How to fix.
        #[help]
        help: Option<String>,
    },
    /// A link whose assembled position does not follow from the file.
    #[error("cannot place link `{link}`: {reason}")]
    #[diagnostic(code("cmech::check::not_placed"))]
    NotPlaced {
        /// The link.
        link: String,
        /// What is unknown.
        reason: String,
        /// Its declaration.
        #[label("position unknown")]
        at: Span,
        /// How to fix.
        #[help]
        help: Option<String>,
    },
    /// A torque at a joint that cannot turn.
    #[error("torque `{load}` acts at `{joint}`, a {kind} that cannot turn")]
    #[diagnostic(
        code("cmech::check::torque_on_clamp"),
        help("apply input torques at a pin, a ground revolute or a pinned slider")
    )]
    TorqueOnClamp {
        /// The load.
        load: String,
        /// The joint.
        joint: String,
        /// "ground clamp", "clamp", ...
        kind: String,
        /// The load.
        #[label(primary, "this torque does no work")]
        at: Span,
        /// The joint declaration.
        #[label("`{joint}` holds its ends' angles")]
        joint_at: Span,
    },
    /// A probe that names something that does not exist.
    #[error("unknown probe target `{target}`")]
    #[diagnostic(code("cmech::check::unknown_probe_target"))]
    UnknownProbeTarget {
        /// As written.
        target: String,
        /// Where.
        #[label("no {kind} of this name")]
        at: Span,
        /// "link" or "joint".
        kind: String,
        /// Suggestion.
        #[help]
        help: Option<String>,
    },
    /// Two pieces of a piecewise profile overlap.
    #[error("{message}")]
    #[diagnostic(
        code("cmech::check::piecewise_overlap"),
        help("each time belongs to exactly one piece: end a piece where the next begins")
    )]
    PiecewiseOverlap {
        /// Which times.
        message: String,
        /// The later piece.
        #[label(primary, "overlaps")]
        at: Span,
        /// The earlier piece.
        #[label("this piece")]
        other: Span,
    },
    /// A piecewise profile leaves times uncovered.
    #[error("{message}")]
    #[diagnostic(
        code("cmech::check::piecewise_gap"),
        help("cover every time from 0 on; write `a <= t < b : 0` for a pause")
    )]
    PiecewiseGap {
        /// Which times.
        message: String,
        /// The piece after the gap.
        #[label("{label}")]
        at: Span,
        /// Label text.
        label: String,
    },
    /// A material library could not be loaded or read.
    #[error("{message}")]
    #[diagnostic(code("cmech::check::library"))]
    Library {
        /// What went wrong.
        message: String,
        /// The `library` declaration or the reference.
        #[label("here")]
        at: Span,
        /// Advice.
        #[help]
        help: Option<String>,
    },
    /// Anything else that makes the model invalid.
    #[error("{message}")]
    #[diagnostic(code("cmech::check::invalid"))]
    Invalid {
        /// What is wrong.
        message: String,
        /// Where.
        #[label("{label}")]
        at: Span,
        /// Label text.
        label: String,
        /// Advice.
        #[help]
        help: Option<String>,
    },
    /// A model that is valid but probably not what was meant (warning).
    #[error("{message}")]
    #[diagnostic(code("cmech::check::suspicious"), severity(Warning))]
    Suspicious {
        /// What looks wrong.
        message: String,
        /// Where.
        #[label("{label}")]
        at: Span,
        /// Label text.
        label: String,
        /// Advice.
        #[help]
        help: Option<String>,
    },
    /// A broken invariant inside cmech (a bug, not a user error).
    #[error("internal error: {message} (this is a bug in cmech, please report it)")]
    #[diagnostic(code("cmech::internal"))]
    Internal {
        /// What broke.
        message: String,
    },
}

impl MechError {
    /// The primary span, if any (used to sort problems in source order).
    pub fn primary_span(&self) -> Option<Span> {
        use MechError::*;
        match self {
            Syntax { at, .. }
            | UnknownName { at, .. }
            | DuplicateName { at, .. }
            | WrongDimension { at, .. }
            | MissingUnit { at, .. }
            | UnknownUnit { at, .. }
            | MissingProperty { at, .. }
            | UnknownProperty { at, .. }
            | WrongValue { at, .. }
            | OutOfRange { at, .. }
            | DurationShorterThanStep { at, .. }
            | NewmarkUnstable { at, .. }
            | EndInTwoJoints { at, .. }
            | UnconnectedLink { at, .. }
            | NoGround { at, .. }
            | ChainNotClosed { at, .. }
            | NotPlaced { at, .. }
            | TorqueOnClamp { at, .. }
            | UnknownProbeTarget { at, .. }
            | PiecewiseOverlap { at, .. }
            | PiecewiseGap { at, .. }
            | Library { at, .. }
            | Invalid { at, .. }
            | Suspicious { at, .. } => Some(*at),
            Internal { .. } => None,
        }
    }

    /// Every span the diagnostic points at (for span sanity tests).
    pub fn all_spans(&self) -> Vec<Span> {
        let mut v: Vec<Span> = self.primary_span().into_iter().collect();
        match self {
            MechError::DuplicateName { first, .. } | MechError::EndInTwoJoints { first, .. } => {
                v.push(*first)
            }
            MechError::DurationShorterThanStep { step_at, .. } => v.push(*step_at),
            MechError::TorqueOnClamp { joint_at, .. } => v.push(*joint_at),
            MechError::PiecewiseOverlap { other, .. } => v.push(*other),
            MechError::ChainNotClosed { joints, .. } => v.extend(joints.iter().map(|l| *l.inner())),
            _ => {}
        }
        v
    }
}

/// Every problem found in one file, with the file attached.
#[derive(Debug, Clone, thiserror::Error, Diagnostic)]
#[error("{} problem(s) in {}", items.len(), src.name())]
pub struct Diagnostics {
    /// The file.
    #[source_code]
    pub src: NamedSource<Arc<str>>,
    /// The problems, in source order.
    #[related]
    pub items: Vec<MechError>,
}

impl Diagnostics {
    /// Attach `items` to `src`, sorted in source order (stable).
    pub fn new(src: &SourceFile, mut items: Vec<MechError>) -> Self {
        items.sort_by_key(|e| e.primary_span().map_or(usize::MAX, |s| s.offset()));
        Diagnostics {
            src: NamedSource::new(src.name.clone(), src.text.clone()),
            items,
        }
    }
}

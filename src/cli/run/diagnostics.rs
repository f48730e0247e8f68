//! The miette reports of a run that could not be set up or stopped at a
//! failed solve, labelled at the declaration's source span.

use super::*;

/// The solver stopped at a step it could not solve.
#[derive(Debug, thiserror::Error, Diagnostic)]
#[error("{message}")]
#[diagnostic(code("cmech::run::solver_failed"))]
pub(super) struct SolverFailed {
    message: String,
    #[source_code]
    src: NamedSource<Arc<str>>,
    #[label("{label}")]
    at: Option<SourceSpan>,
    label: String,
    #[help]
    help: Option<String>,
}

/// The mechanism could not be set up for solving.
#[derive(Debug, thiserror::Error, Diagnostic)]
#[error("{message}")]
#[diagnostic(code("cmech::run::setup"))]
pub(super) struct SetupFailed {
    message: String,
    #[source_code]
    src: NamedSource<Arc<str>>,
    #[label(collection)]
    spans: Vec<LabeledSpan>,
    #[help]
    help: Option<String>,
}

pub(super) fn report(d: impl Diagnostic + Send + Sync + 'static) {
    eprintln!("{:?}", miette::Report::new(d));
}

pub(super) fn named(src: &SourceFile) -> NamedSource<Arc<str>> {
    NamedSource::new(src.name.clone(), src.text.clone())
}

pub(super) fn origin_words(m: &Mechanism, o: Origin) -> String {
    match o {
        Origin::Link(id) => m
            .links
            .get(id.index())
            .map_or("a link".into(), |l| format!("link `{}`", l.name)),
        Origin::Joint(id) => m
            .joints
            .get(id.index())
            .map_or("a joint".into(), |j| format!("joint `{}`", j.name)),
        Origin::Load(i) => format!("load #{}", i + 1),
        Origin::Probe(i) => m
            .probes
            .get(i)
            .map_or("a probe".into(), |p| format!("probe `{}`", p.name)),
        Origin::Initial => "the `initial` block".into(),
        Origin::Simulate => "the `simulate` block".into(),
    }
}

/// The miette report of a [`SetupError`], labelling every declaration
/// involved.
pub(super) fn setup_report(
    e: &SetupError,
    mech: &Mechanism,
    src: &SourceFile,
    spans: &cmech::check::SpanTable,
) -> SetupFailed {
    let labels = e
        .origins
        .iter()
        .filter_map(|&o| {
            spans
                .span(o)
                .map(|s| LabeledSpan::new_with_span(Some(origin_words(mech, o)), s))
        })
        .collect();
    SetupFailed {
        message: format!("cannot set up `{}` for solving: {}", mech.name, e.message),
        src: named(src),
        spans: labels,
        help: (!e.hint.is_empty()).then(|| e.hint.clone()),
    }
}

/// The miette report of a solver failure: time, step, reason, the largest
/// residual labelled at its declaration, and what to try.
pub(super) fn failure_report(
    f: &SimFailure,
    mech: &Mechanism,
    src: &SourceFile,
    span: Option<SourceSpan>,
    t_end: f64,
    dir: &Path,
) -> SolverFailed {
    let worst = f.worst_residual.as_deref();
    let mut message = format!(
        "the solver failed at t = {} s (step {}): {}",
        secs(f.t),
        f.step,
        f.reason
    );
    if let Some(w) = worst {
        message.push_str(&format!("; largest residual: {w}"));
    }
    let label = match (worst, f.origin) {
        (Some(w), _) => format!(
            "largest residual `{w}` (scaled |r| = {:.3e})",
            f.residual_norm
        ),
        (None, Some(o)) => format!(
            "{} (scaled |r| = {:.3e})",
            origin_words(mech, o),
            f.residual_norm
        ),
        (None, None) => String::new(),
    };
    let mut help = f.hint.clone();
    if help.is_empty() {
        help = "try a smaller --dt, more --nodes, or a dissipative scheme (--scheme gen-alpha:0.8)"
            .into();
    }
    help.push_str(&format!(
        "\nresults up to t = {} s were written to {}",
        secs(t_end),
        dir.display()
    ));
    SolverFailed {
        message,
        src: named(src),
        at: span,
        label,
        help: Some(help),
    }
}

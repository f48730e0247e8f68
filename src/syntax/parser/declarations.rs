//! Lowering of pest pairs into the AST, per declaration kind: the file
//! header and its items (material, section, link, joint, ground, input,
//! gravity, initial, simulate, probe), ground options, loads and the
//! target search `find`.

use super::values::{
    build_block, build_call, build_path, build_property, build_quantity, build_value, build_vector,
    string_text,
};
use super::{ident, internal, kids, next, span_of, Rule};
use crate::diag::MechError;
use crate::syntax::ast::*;
use pest::iterators::Pair;

pub(super) fn build_file(p: Pair<'_, Rule>) -> Result<File, MechError> {
    let mut it = kids(p);
    let mech = next(&mut it, "mechanism")?;
    let mut mi = kids(mech);
    let name = ident(next(&mut mi, "mechanism name")?);
    let title = mi.next().map(|s| string_text(&s));
    let mut items = Vec::new();
    for item in it {
        items.push(build_item(item)?);
    }
    Ok(File { name, title, items })
}

pub(super) fn build_item(p: Pair<'_, Rule>) -> Result<Item, MechError> {
    let span = span_of(&p);
    let rule = p.as_rule();
    let mut it = kids(p.clone());
    Ok(match rule {
        Rule::library_decl => {
            let name = ident(next(&mut it, "library name")?);
            let s = next(&mut it, "library path")?;
            Item::Library {
                name,
                path: string_text(&s),
                path_span: span_of(&s),
                span,
            }
        }
        Rule::material_decl => {
            let name = ident(next(&mut it, "material name")?);
            let mut base = None;
            let mut props = Vec::new();
            for c in it {
                match c.as_rule() {
                    Rule::path => base = Some(build_path(c)?),
                    Rule::block => props = build_block(c)?,
                    _ => return Err(internal("material")),
                }
            }
            Item::Material {
                name,
                base,
                props,
                span,
            }
        }
        Rule::section_decl => {
            let name = ident(next(&mut it, "section name")?);
            let shape = build_call(next(&mut it, "section shape")?)?;
            Item::Section { name, shape, span }
        }
        Rule::link_decl => {
            let name = ident(next(&mut it, "link name")?);
            let props = build_block(next(&mut it, "link block")?)?;
            Item::Link { name, props, span }
        }
        Rule::joint_decl => {
            let name = ident(next(&mut it, "joint name")?);
            let kind = build_call(next(&mut it, "joint kind")?)?;
            let at = match it.next() {
                Some(a) => Some(build_vector(next(&mut kids(a), "at vector")?)?),
                None => None,
            };
            Item::Joint {
                name,
                kind,
                at,
                span,
            }
        }
        Rule::ground_decl => {
            let name = ident(next(&mut it, "ground name")?);
            let kind_pair = next(&mut it, "ground kind")?;
            let kind = ident(next(&mut kids(kind_pair), "ground kind ident")?);
            let mut opts = Vec::new();
            for o in it {
                opts.push(build_ground_opt(o)?);
            }
            Item::Ground {
                name,
                kind,
                opts,
                span,
            }
        }
        Rule::input_decl => Item::Input(build_load(p)?),
        Rule::gravity_decl => Item::Gravity {
            value: build_vector(next(&mut it, "gravity vector")?)?,
            span,
        },
        Rule::initial_decl => {
            let inner = next(&mut it, "initial kind")?;
            match inner.as_rule() {
                Rule::initial_straight => Item::Initial(Initial::Straight(span)),
                _ => {
                    let mut loads = Vec::new();
                    let mut finds = Vec::new();
                    for s in kids(inner) {
                        match s.as_rule() {
                            Rule::static_load => loads.push(build_load(s)?),
                            Rule::find_stmt => finds.push(build_find(s)?),
                            _ => return Err(internal("initial static")),
                        }
                    }
                    Item::Initial(Initial::Static { loads, finds, span })
                }
            }
        }
        Rule::path_decl => {
            let keyword = p.clone().into_inner().next().map_or(span, |k| span_of(&k));
            let mut d = PathDecl {
                loads: Vec::new(),
                controls: Vec::new(),
                props: Vec::new(),
                keyword,
                span,
            };
            for s in it {
                match s.as_rule() {
                    Rule::static_load => d.loads.push(build_load(s)?),
                    Rule::property => d.props.push(build_property(s)?),
                    Rule::vary_stmt | Rule::drive_stmt => d.controls.push(build_control(s)?),
                    _ => return Err(internal("path")),
                }
            }
            Item::Path(d)
        }
        Rule::simulate_decl => {
            let keyword = p.clone().into_inner().next().map_or(span, |k| span_of(&k));
            Item::Simulate {
                props: build_block(next(&mut it, "simulate block")?)?,
                keyword,
                span,
            }
        }
        Rule::probe_decl => {
            let name = ident(next(&mut it, "probe name")?);
            let w = next(&mut it, "probe kind")?;
            let what = match w.as_rule() {
                Rule::call => build_call(w)?,
                _ => Call {
                    span: span_of(&w),
                    name: ident(w),
                    args: Vec::new(),
                },
            };
            Item::Probe { name, what, span }
        }
        Rule::param_decl => {
            let name = ident(next(&mut it, "parameter name")?);
            let value = build_quantity(next(&mut it, "parameter value")?)?;
            Item::Param { name, value, span }
        }
        _ => return Err(internal("unknown item")),
    })
}

pub(super) fn build_ground_opt(o: Pair<'_, Rule>) -> Result<GroundOpt, MechError> {
    let span = span_of(&o);
    let rule = o.as_rule();
    let mut it = kids(o);
    Ok(match rule {
        Rule::holds_opt => {
            let mut paths = Vec::new();
            for p in it {
                paths.push(build_path(p)?);
            }
            GroundOpt::Holds(paths, span)
        }
        Rule::at_opt => GroundOpt::At(build_vector(next(&mut it, "at")?)?, span),
        Rule::angle_opt => GroundOpt::Angle(build_quantity(next(&mut it, "angle")?)?, span),
        Rule::along_opt => {
            let a = next(&mut it, "along")?;
            let along = match a.as_rule() {
                Rule::quantity => Along::Angle(build_quantity(a)?),
                _ => Along::Axis(ident(a)),
            };
            GroundOpt::Along(along, span)
        }
        Rule::through_opt => GroundOpt::Through(build_vector(next(&mut it, "through")?)?, span),
        Rule::rotation_opt => GroundOpt::Rotation(build_value(next(&mut it, "rotation")?)?, span),
        Rule::clamped_opt => GroundOpt::Clamped(span),
        _ => return Err(internal("ground option")),
    })
}

pub(super) fn build_load(p: Pair<'_, Rule>) -> Result<LoadDecl, MechError> {
    let span = span_of(&p);
    let mut it = kids(p);
    let name = ident(next(&mut it, "load name")?);
    let spec = next(&mut it, "load spec")?;
    let spec = match spec.as_rule() {
        Rule::torque_spec => {
            let mut si = kids(spec);
            let on = ident(next(&mut si, "torque link")?);
            let at = ident(next(&mut si, "torque joint")?);
            let mut against = None;
            let mut v = next(&mut si, "torque value")?;
            if v.as_rule() == Rule::against {
                against = Some(ident(next(&mut kids(v), "against link")?));
                v = next(&mut si, "torque value")?;
            }
            LoadSpec::Torque {
                on,
                at,
                against,
                value: build_value(v)?,
            }
        }
        Rule::moment_spec => {
            let mut si = kids(spec);
            let on = build_path(next(&mut si, "moment end")?)?;
            let value = build_value(next(&mut si, "moment value")?)?;
            LoadSpec::Moment { on, value }
        }
        _ => {
            let mut si = kids(spec);
            let on = build_path(next(&mut si, "force end")?)?;
            let value = build_vector(next(&mut si, "force vector")?)?;
            LoadSpec::Force { on, value }
        }
    };
    Ok(LoadDecl { name, spec, span })
}

pub(super) fn build_find(p: Pair<'_, Rule>) -> Result<FindStmt, MechError> {
    let span = span_of(&p);
    let mut it = kids(p);
    let unknown = ident(next(&mut it, "find unknown")?);
    let mut guess = None;
    let mut t = next(&mut it, "find target")?;
    if t.as_rule() == Rule::find_guess {
        guess = Some(build_quantity(next(&mut kids(t), "guess")?)?);
        t = next(&mut it, "find target")?;
    }
    let target = build_path(t)?;
    let value = build_quantity(next(&mut it, "find value")?)?;
    Ok(FindStmt {
        unknown,
        guess,
        target,
        value,
        span,
    })
}

/// `vary P from A to B` or `drive LINK.END.COORD from A to B`.
fn build_control(p: Pair<'_, Rule>) -> Result<PathControl, MechError> {
    let span = span_of(&p);
    let rule = p.as_rule();
    let mut it = kids(p);
    let head = next(&mut it, "path control")?;
    let from = build_quantity(next(&mut it, "path start")?)?;
    let to = build_quantity(next(&mut it, "path end")?)?;
    Ok(if rule == Rule::vary_stmt {
        PathControl::Vary {
            unknown: ident(head),
            from,
            to,
            span,
        }
    } else {
        PathControl::Drive {
            target: build_path(head)?,
            from,
            to,
            span,
        }
    })
}

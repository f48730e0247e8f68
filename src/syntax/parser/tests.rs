//! Unit tests of the parser: the paper's profile as printed, quantities,
//! keywords, precedence, syntax-error messages.

use super::*;

fn parse(s: &str) -> File {
    match parse_file(s) {
        Ok(f) => f,
        Err(e) => panic!("{e:?}"),
    }
}

#[test]
fn paper_profile_as_printed() {
    let f = parse(
        "mechanism m\ninput M = torque on crank at O = piecewise(t [s]) [N*m] {\n\
         0 <= t < 0.2 : 500t\n 0.2 <= t < 0.4 : 100\n\
         0.4 <= t < 0.6 : 100 - 500(t - 0.4)\n 0.6 <= t : 0\n}\n",
    );
    let Item::Input(LoadDecl {
        spec: LoadSpec::Torque { value, .. },
        ..
    }) = &f.items[0]
    else {
        panic!("not a torque")
    };
    let ValueKind::Piecewise(_, pieces) = &value.kind else {
        panic!("not piecewise")
    };
    assert_eq!(pieces.len(), 4);
    assert_eq!(pieces[3].to, None);
    assert!(matches!(
        pieces[2].value.kind,
        ExprKind::Bin(BinOp::Sub, _, _)
    ));
}

#[test]
fn unit_is_not_the_next_property() {
    let f = parse("mechanism m material s { nu = 0.3 rho = 2770 kg/m^3 E = 1 GPa }");
    let Item::Material { props, .. } = &f.items[0] else {
        panic!()
    };
    assert_eq!(props.len(), 3);
    let ValueKind::Quantity(q) = &props[1].value.kind else {
        panic!()
    };
    assert_eq!(q.unit.as_ref().map(|u| u.0.as_str()), Some("kg/m^3"));
}

fn quantity(text: &str) -> Quantity {
    let f = parse(&format!("mechanism m\nsimulate {{ step = {text} }}"));
    let Item::Simulate { props, .. } = &f.items[0] else {
        panic!()
    };
    let ValueKind::Quantity(q) = &props[0].value.kind else {
        panic!("not a quantity: {:?}", props[0].value)
    };
    q.clone()
}

#[test]
fn quantities() {
    let q = quantity("1/2");
    assert!((q.value - 0.5).abs() < 1e-15 && q.unit.is_none());
    let q = quantity("\u{2212}9.81 m/s^2");
    assert!((q.value + 9.81).abs() < 1e-15);
    assert_eq!(q.unit.map(|u| u.0), Some("m/s^2".to_string()));
    assert_eq!(quantity("2 1/s").unit.map(|u| u.0), Some("1/s".to_string()));
    assert!((quantity("2.1e11 Pa").value - 2.1e11).abs() < 1.0);
    // The span ends at the last token, not at trailing space or comments.
    let q = quantity("5 mm   /* five */");
    assert_eq!(q.span.len(), 4);
}

#[test]
fn keywords_end_a_quantity() {
    let f = parse("mechanism m\nground g = clamp at (0 m, 0 m) angle 0 deg holds a.start");
    let Item::Ground { opts, .. } = &f.items[0] else {
        panic!()
    };
    assert_eq!(opts.len(), 3);
    // A missing unit does not swallow the next keyword.
    let f = parse("mechanism m\nground g = clamp at (0 m, 0 m) angle 0 holds a.start");
    let Item::Ground { opts, .. } = &f.items[0] else {
        panic!()
    };
    assert!(matches!(&opts[1], GroundOpt::Angle(q, _) if q.unit.is_none()));
    assert!(matches!(&opts[2], GroundOpt::Holds(..)));
}

#[test]
fn keywords_need_a_word_boundary() {
    assert!(parse_file("mechanism m\nlinkage { }").is_err());
    assert!(parse_file("mechanismm").is_err());
}

#[test]
fn expressions_precedence() {
    let f =
        parse("mechanism m\ninput x = torque on a at b = formula(t [s]) [N*m] { -2^2 + 3t / 2 }");
    let Item::Input(LoadDecl {
        spec: LoadSpec::Torque { value, .. },
        ..
    }) = &f.items[0]
    else {
        panic!()
    };
    let ValueKind::Formula(_, e) = &value.kind else {
        panic!()
    };
    // (-(2^2)) + ((3 t) / 2)
    let ExprKind::Bin(BinOp::Add, l, r) = &e.kind else {
        panic!("{e:?}")
    };
    assert!(
        matches!(&l.kind, ExprKind::Neg(p) if matches!(p.kind, ExprKind::Bin(BinOp::Pow, _, _)))
    );
    assert!(
        matches!(&r.kind, ExprKind::Bin(BinOp::Div, m, _) if matches!(m.kind, ExprKind::Bin(BinOp::Mul, _, _)))
    );
}

#[test]
fn missing_value_is_reported_at_the_equals_sign() {
    let text = "mechanism m\nlink a {\n  length =\n  material = s\n}";
    let MechError::Syntax { message, at } = parse_file(text).unwrap_err() else {
        panic!()
    };
    assert_eq!(message, "expected a value after `=`");
    assert_eq!(&text[at.offset()..at.offset() + 1], "=");
    assert_eq!(
        at.offset(),
        text.find("= \n").unwrap_or(text.find("=\n").unwrap())
    );
}

#[test]
fn syntax_error_names_tokens_not_rules() {
    let e = parse_file("mechanism m\nlink crank length = 1 m }").unwrap_err();
    let MechError::Syntax { message, .. } = e else {
        panic!()
    };
    assert_eq!(message, "expected `{`");
}

//! Parse errors that point a new user at the fix: `**` gets "use ^ for powers", tokens are
//! quoted once.

use brunovsky_sym::{SymError, parse};

#[test]
fn double_star_gets_the_power_hint() {
    match parse("c*x3**2") {
        Err(SymError::ParseError {
            line,
            column,
            token,
            expected,
        }) => {
            assert_eq!((line, column), (1, 6), "at the second `*`");
            assert_eq!(token, "`*`");
            assert!(expected.contains("use ^ for powers"), "{expected}");
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
    // on a later line too
    let e = parse("x +\n y**3").unwrap_err().to_string();
    assert!(
        e.contains("line 2, column 4") && e.contains("use ^ for powers"),
        "{e}"
    );
    // a `*` that does not follow another `*` directly is a plain error, not a power
    let e = parse("c * *x").unwrap_err().to_string();
    assert!(!e.contains("use ^"), "{e}");
    let e = parse("c*/x").unwrap_err().to_string();
    assert!(!e.contains("use ^"), "{e}");
    // and the power written with ^ parses
    assert_eq!(parse("c*x3^2").unwrap(), parse("c*(x3*x3)").unwrap());
}

#[test]
fn juxtaposed_names_are_quoted_once() {
    match parse("m x1^2") {
        Err(SymError::ParseError { token, .. }) => assert_eq!(token, "name `x1`"),
        other => panic!("expected a parse error, got {other:?}"),
    }
}

//! Shared DAGs: every traversal is memoized, so a DAG whose tree is astronomically large
//! (each level uses the previous one three times) is still handled in time linear in its nodes.

use std::collections::HashMap;

use brunovsky_sym::{Expr, Symbol, compile, parse};

#[test]
fn traversals_are_linear_in_dag_size() {
    let xs = Symbol::new("x");
    let x = Expr::symbol(&xs);
    let mut e = x.clone();
    for _ in 0..60 {
        // tree size ~ 3^60, DAG size ~ 6 * 60
        e = e.sin() * e.cos() + &e;
    }
    assert!(e.node_count() < 1000, "{}", e.node_count());
    let d = e.diff(&xs);
    assert!(d.node_count() < 20_000, "{}", d.node_count());
    let b = HashMap::from([(xs.clone(), 0.3)]);
    let v = e.eval(&b).unwrap();
    let dv = d.eval(&b).unwrap();
    let h = 1e-6;
    let fd = (e.eval(&HashMap::from([(xs.clone(), 0.3 + h)])).unwrap()
        - e.eval(&HashMap::from([(xs.clone(), 0.3 - h)])).unwrap())
        / (2.0 * h);
    assert!((dv - fd).abs() <= 1e-5 * dv.abs().max(1.0), "{dv} vs {fd}");
    let c = compile(&[e.clone(), d.clone()], std::slice::from_ref(&xs)).unwrap();
    let mut out = [0.0; 2];
    c.evaluator().eval(&[0.3], &mut out);
    assert!((out[0] - v).abs() <= 1e-12 * v.abs().max(1.0));
    assert!((out[1] - dv).abs() <= 1e-9 * dv.abs().max(1.0));
    let y = Expr::sym("y");
    let s = e.subs(&HashMap::from([(xs.clone(), y.clone())]));
    assert_eq!(s.free_symbols().len(), 1);
    assert!(s.depends_on(&Symbol::new("y")));
}

#[test]
fn entire_expressions_are_those_defined_at_every_finite_point() {
    let entire = [
        "x1 + 2*x2^3",
        "sin(x1)*cos(x2) + exp(x1*x2)",
        "abs(x1 - 1)^2",
        "pi*x1/4 + 0.5",
        "sin(cos(exp(x1)))",
    ];
    let not_entire = [
        "1/x1",
        "x1^(1/2)",
        "tan(x1)",
        "ln(1 + x1^2)",
        "sin(x1)/cos(x2)",
        "x1 + exp(1/x2)",
    ];
    for s in entire {
        assert!(parse(s).unwrap().is_entire(), "{s} should be entire");
    }
    for s in not_entire {
        assert!(!parse(s).unwrap().is_entire(), "{s} has a pole or a branch point");
    }
    let all: Vec<_> = entire.iter().map(|s| parse(s).unwrap()).collect();
    assert!(Expr::all_entire(&all));
    let mut with_pole = all.clone();
    with_pole.push(parse("x2/(1 + x1)").unwrap());
    assert!(!Expr::all_entire(&with_pole));
}

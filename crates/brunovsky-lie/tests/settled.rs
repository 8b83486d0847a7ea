//! Sampled passes that the exact analysis has settled on the whole box run on the region's
//! random points only (a numeric cross-check); every other pass keeps its grid.

mod common;

use std::collections::BTreeMap;

use brunovsky_lie::{ControlAffine, Derivation, RankTolerance, Region, Settled, check_linearizability};
use brunovsky_sym::parse;
use common::syms;

fn system(states: &[&str], f: &[&str], g: &[&str], params: &[(&str, f64)]) -> ControlAffine {
    let p: BTreeMap<_, _> = params
        .iter()
        .map(|(k, v)| (brunovsky_sym::Symbol::new(k), Some(*v)))
        .collect();
    ControlAffine::new(
        "t",
        syms(states),
        syms(&["u"]),
        f.iter().map(|e| parse(e).unwrap()).collect(),
        vec![g.iter().map(|e| parse(e).unwrap()).collect()],
        vec![],
        p,
    )
    .unwrap()
}

const GRID_AND_RANDOM_3: usize = 125 + 64;

#[test]
fn constant_rank_is_cross_checked_on_the_random_points_only() {
    // a chain with trigonometric couplings: det M and Delta's minor are nonzero numbers
    let sys = system(
        &["x1", "x2", "x3"],
        &["x2 + sin(x1)/10", "x3 + cos(x1)*x2/5", "0"],
        &["0", "0", "1"],
        &[],
    );
    let region = Region::cube(3, -1.0, 1.0).unwrap();
    let lin = check_linearizability(&sys, &region, RankTolerance::default()).unwrap();
    assert_eq!(lin.controllability.region.settled, Settled::Everywhere);
    assert_eq!(lin.controllability.region.points, 64);
    assert_eq!(lin.controllability.region.deficient_count, 0);
    assert_eq!(lin.involutivity.settled, Settled::Everywhere);
    assert_eq!(lin.involutivity.points, 64);
    assert_eq!(lin.involutivity.failing_count, 0);
    // the scalar scans keep the whole sample
    assert_eq!(lin.points, GRID_AND_RANDOM_3);
    let d = Derivation::run(&sys, Some(&parse("x1").unwrap()), &region).unwrap();
    let rt = d.round_trip.as_ref().unwrap();
    assert_eq!(rt.settled, Settled::Everywhere);
    assert!(rt.holds && rt.points <= 64, "{rt:?}");
    let text = d.to_text();
    assert!(text.contains("0 of 64 (the random points only"), "{text}");
    // without random points there is nothing to cross-check with: the grid stays
    let no_random = region.clone().with_random(0, 1);
    let lin = check_linearizability(&sys, &no_random, RankTolerance::default()).unwrap();
    assert_eq!(lin.controllability.region.points, 125);
}

#[test]
fn a_field_with_a_pole_keeps_the_grid() {
    // the same chain with 1/(2 + x1): defined on the box, but not entire, so not settled
    let sys = system(
        &["x1", "x2", "x3"],
        &["x2", "x3 + x2/(2 + x1)", "0"],
        &["0", "0", "1"],
        &[],
    );
    let region = Region::cube(3, -1.0, 1.0).unwrap();
    let lin = check_linearizability(&sys, &region, RankTolerance::default()).unwrap();
    assert_eq!(lin.controllability.region.settled, Settled::No);
    assert_eq!(lin.controllability.region.points, GRID_AND_RANDOM_3);
}

#[test]
fn a_state_dependent_minor_is_settled_only_when_certified_on_the_box() {
    // x1' = (c + x1^2) x2, x2' = u: det M = -(c + x1^2)
    let region = Region::cube(2, -1.0, 1.0).unwrap();
    let grid_and_random = 25 + 64;
    let away = system(&["x1", "x2"], &["(c + x1^2)*x2", "0"], &["0", "1"], &[("c", 2.0)]);
    let lin = check_linearizability(&away, &region, RankTolerance::default()).unwrap();
    assert_eq!(lin.controllability.region.settled, Settled::OnTheBox);
    assert_eq!(lin.controllability.region.points, 64);
    // c = -1/4: det M = 0 at x1 = +-1/2, inside the box: the grid stays and finds it
    let through = system(
        &["x1", "x2"],
        &["(c + x1^2)*x2", "0"],
        &["0", "1"],
        &[("c", -0.25)],
    );
    let lin = check_linearizability(&through, &region, RankTolerance::default()).unwrap();
    assert_eq!(lin.controllability.region.settled, Settled::No);
    assert_eq!(lin.controllability.region.points, grid_and_random);
    assert!(lin.singular_set_found);
    // c = -1: det M = 0 on the box's edge x1 = +-1 (the widened box sees it): the grid stays
    let edge = system(
        &["x1", "x2"],
        &["(c + x1^2)*x2", "0"],
        &["0", "1"],
        &[("c", -1.0)],
    );
    let lin = check_linearizability(&edge, &region, RankTolerance::default()).unwrap();
    assert_eq!(lin.controllability.region.settled, Settled::No);
    assert!(lin.controllability.region.deficient_count > 0);
}

#[test]
fn newton_reaching_x_only_to_its_accuracy_is_not_another_preimage() {
    // a made-up 9-state chain (a levitated mass, a lagging coil, a six-stage filter): T's
    // Jacobian has entries up to about (R/L)^6, so Newton's residual test is met while x is
    // off by more than the round trip's tol; that is not evidence of another preimage
    let sys = system(
        &["y", "v", "i", "f1", "f2", "f3", "f4", "f5", "f6"],
        &[
            "v",
            "-9.81 + c*i^2/(1 + y^2) - v/10",
            "-R/L*i + f1",
            "f2 - f1",
            "f3 - f2/2",
            "f4 + sin(f3)/10",
            "f5",
            "f6 - f5/4",
            "0",
        ],
        &["0", "0", "0", "0", "0", "0", "0", "0", "1"],
        &[("c", 0.5), ("R", 2.0), ("L", 0.1)],
    );
    let mut bounds = vec![(-2.0, 2.0); 9];
    bounds[0] = (-1.0, 1.0);
    bounds[2] = (0.5, 3.0);
    let region = Region::new(bounds).unwrap();
    let d = Derivation::run(&sys, Some(&parse("y").unwrap()), &region).unwrap();
    let rt = d.round_trip.as_ref().unwrap();
    assert_eq!(rt.settled, Settled::No, "T has no closed form");
    assert!(rt.newton_inaccurate_count > 0, "{rt:?}");
    assert_eq!(rt.newton_other_preimage_count, 0, "{:?}", rt.newton_failures);
    assert!(!rt.holds, "without a closed form those points are not verified");
    let text = d.to_text();
    assert!(
        text.contains("reached x only to within Newton's accuracy"),
        "{text}"
    );
}

/// Every candidate of the output search, decided by the exact check alone (no screen).
fn outputs_by_exact_check(sys: &ControlAffine) -> Vec<String> {
    let n = sys.n();
    let mut found = vec![];
    for s in sys.states() {
        if brunovsky_lie::check_linearizing_output(sys, &brunovsky_sym::Expr::symbol(s))
            .unwrap()
            .works
        {
            found.push(s.name().to_string());
        }
    }
    for idx in 0..3usize.pow(n as u32) {
        let mut k = idx;
        let coeffs: Vec<i64> = (0..n)
            .map(|_| {
                let d = (k % 3) as i64 - 1;
                k /= 3;
                d
            })
            .collect();
        let nonzero: Vec<i64> = coeffs.iter().copied().filter(|&d| d != 0).collect();
        if nonzero.len() < 2 || nonzero[0] < 0 {
            continue;
        }
        let lambda = coeffs
            .iter()
            .zip(sys.states())
            .filter(|(d, _)| **d != 0)
            .fold(brunovsky_sym::Expr::zero(), |acc, (d, s)| {
                acc + brunovsky_sym::Expr::int(*d) * brunovsky_sym::Expr::symbol(s)
            });
        if brunovsky_lie::check_linearizing_output(sys, &lambda)
            .unwrap()
            .works
        {
            found.push(lambda.to_string());
        }
    }
    found
}

#[test]
fn the_interval_screen_of_the_output_search_finds_what_the_exact_check_finds() {
    let systems = [
        // a linear chain driven at two states: combinations such as x1 - x2 + x3 work
        system(&["x1", "x2", "x3"], &["x2", "x3", "0"], &["0", "1", "1"], &[]),
        // a trigonometric chain (only x1 works) and one with a parameter value
        system(
            &["x1", "x2", "x3", "x4"],
            &["x2", "-sin(x1) + x3/2", "x4", "x1/2 - x3 + c*sin(x3)"],
            &["0", "0", "0", "1"],
            &[("c", 0.3)],
        ),
        system(
            &["x1", "x2", "x3"],
            &["x2 + x3", "x3*cos(x1)", "0"],
            &["0", "1", "1"],
            &[],
        ),
    ];
    for sys in &systems {
        let search = brunovsky_lie::search_linearizing_outputs(sys, 1).unwrap();
        let got: Vec<String> = search.found.iter().map(|c| c.lambda.to_string()).collect();
        assert_eq!(got, outputs_by_exact_check(sys));
    }
    // in the first system only a combination works: the screen must not reject it
    let search = brunovsky_lie::search_linearizing_outputs(&systems[0], 1).unwrap();
    let names: Vec<String> = search.found.iter().map(|c| c.lambda.to_string()).collect();
    assert_eq!(names, ["x1 - x2 + x3"]);
}

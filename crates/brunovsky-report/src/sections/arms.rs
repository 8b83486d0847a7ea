//! Section: serial-chain arms and multi-input linearization (beyond the course material).
//!
//! - The Puma 560 of `robots/puma560.toml` (Corke & Armstrong-Helouvry's parameters, as in the
//!   Robotics Toolbox's `Puma560` model): its symbolic model built by brunovsky-robot, evaluated
//!   at the toolbox's nominal configuration `qn = [0, pi/4, pi, 0, pi/4, 0]` and compared with the
//!   gravity torques and inertia matrix the toolbox's own tests assert there (printed to four
//!   decimals; reproduced when ours rounds to the same digits).
//! - Spong's two-link flexible-joint arm of `systems/flexible_two_link.toml` (8 states, 2 motor
//!   torques): its MIMO input-state analysis by brunovsky-lie — controllability indices, the
//!   distributions `G_i`, the linearizing outputs, `det A` and the normal-form identity.

use brunovsky_lie::verdict_words;
use brunovsky_lie::{RankTolerance, Region, SingularSet, check_mimo_linearizability, search_mimo_outputs};
use brunovsky_robot::{Model, Robot};

use crate::published::Published;
use crate::{BoxError, Cell, Options, Section, SectionSpec, Table};

/// The section's place in the report.
pub const SPEC: SectionSpec = SectionSpec {
    id: "arms",
    title: "Serial-chain arms and multi-input feedback linearization",
    build,
};

/// The robot file of the Puma 560.
pub const PUMA: &str = "robots/puma560.toml";
/// The two-link flexible-joint arm's system file.
pub const FLEXIBLE_TWO_LINK: &str = "systems/flexible_two_link.toml";

/// The Robotics Toolbox's asserted values at `qn` (tests/test_DHRobot.py of
/// robotics-toolbox-python: `test_gravload`, `test_inertia`), as printed.
const PUMA_G_QN: [&str; 6] = ["-0.0000", "31.6399", "6.0351", "0.0000", "0.0283", "0"];
const PUMA_M_QN: [[&str; 6]; 6] = [
    ["3.6594", "-0.4044", "0.1006", "-0.0025", "0.0000", "-0.0000"],
    ["-0.4044", "4.4137", "0.3509", "0.0000", "0.0024", "0.0000"],
    ["0.1006", "0.3509", "0.9378", "0.0000", "0.0015", "0.0000"],
    ["-0.0025", "0.0000", "0.0000", "0.1925", "0.0000", "0.0000"],
    ["0.0000", "0.0024", "0.0015", "0.0000", "0.1713", "0.0000"],
    ["-0.0000", "0.0000", "0.0000", "0.0000", "0.0000", "0.1941"],
];

fn build(opts: &Options, s: &mut Section) -> Result<(), BoxError> {
    let root = &opts.workspace_root;
    // ---- Puma 560
    let robot = Robot::load(root.join(PUMA))?;
    let model = Model::new(robot)?;
    let qn = [
        0.0,
        std::f64::consts::FRAC_PI_4,
        std::f64::consts::PI,
        0.0,
        std::f64::consts::FRAC_PI_4,
        0.0,
    ];
    let e = model.evaluate(&qn, &[0.0; 6]);
    s.prose(&format!(
        "The Puma 560 of `{PUMA}` (DH parameters and link inertias of Corke & Armstrong-Helouvry 1994, as in \
         Corke's Robotics Toolbox) is modelled symbolically by brunovsky-robot: forward kinematics, the \
         geometric Jacobian, and the spatial-algebra recursions run on the expression DAG: M(q) by the \
         composite-rigid-body algorithm, C(q, q') by the Coriolis recursion (equal to the Christoffel form), \
         G(q) by Newton–Euler, all compiled to native programs. At the toolbox's nominal configuration qn = [0, pi/4, pi, 0, \
         pi/4, 0] the values below are compared with those the toolbox's own tests assert (printed to four \
         decimals). The same model is checked in brunovsky-robot's tests against an independent numeric \
         Newton–Euler pass, and for M symmetric positive definite and M' - 2C skew."
    ));
    let mut tg = Table::published(
        "puma-gravity",
        "Puma 560 gravity torques G(qn) (N m): published and ours",
    );
    for (k, p) in PUMA_G_QN.iter().enumerate() {
        tg.compare(&format!("G{}", k + 1), Published::new(p)?, e.g[k]);
    }
    let mut tm = Table::published(
        "puma-inertia",
        "Puma 560 inertia matrix M(qn) (kg m^2), upper triangle: published and ours",
    );
    for (i, row) in PUMA_M_QN.iter().enumerate() {
        for (j, p) in row.iter().enumerate().skip(i) {
            tm.compare(
                &format!("M[{}][{}]", i + 1, j + 1),
                Published::new(p)?,
                e.m[(i, j)],
            );
        }
    }
    // the status column of a published table (last column)
    let reproduced = |t: &Table| {
        t.rows
            .iter()
            .filter(|r| matches!(r.last(), Some(Cell::Status(st)) if st.is_reproduced()))
            .count()
    };
    s.prose(&format!(
        "Gravity torques: {} of {} reproduced. Inertia matrix: {} of {} entries of the upper triangle reproduced. \
         The symbolic model was built and compiled in {:.2} s.",
        reproduced(&tg),
        PUMA_G_QN.len(),
        reproduced(&tm),
        PUMA_M_QN.len() * (PUMA_M_QN.len() + 1) / 2,
        model.build_time.as_secs_f64()
    ));
    s.table(tg);
    s.table(tm);

    // ---- two-link flexible-joint arm, MIMO
    let file = brunovsky_plants::load_system_file(root.join(FLEXIBLE_TWO_LINK))?;
    let sys = &file.system;
    let bounds: Vec<(f64, f64)> = file.region.iter().map(|b| b.unwrap_or((-2.0, 2.0))).collect();
    let region = Region::new(bounds)?.with_random(64, 1);
    let rep = check_mimo_linearizability(sys, &region, RankTolerance::default())?;
    s.prose(&format!(
        "Spong's two-link flexible-joint arm (`{FLEXIBLE_TWO_LINK}`: link angles, motor angles and their rates, \
         two motor torques) is analysed as a multi-input system: the distributions G_i = span{{ad_f^k g_j : k <= i}}, \
         their ranks and involutivity over the file's region, the controllability indices, then a search for \
         outputs whose relative degrees are the indices and whose decoupling matrix A(x) is nonsingular. \
         Verdict: {} ({}; {} sample points).",
        verdict_words(rep.verdict),
        rep.method,
        rep.points
    ));
    let mut tgd = Table::new(
        "flexible-two-link-g",
        "Two-link flexible-joint arm: the distributions G_i",
        &["G_i", "rank", "involutive"],
    );
    for (i, g) in rep.distributions.iter().enumerate() {
        tgd.row(vec![
            Cell::text(format!("G_{i}")),
            Cell::text(format!("{}", rep.ranks.get(i).copied().unwrap_or(0))),
            Cell::text(match (g.involutive, &g.involutivity_method) {
                (Some(v), Some(m)) => format!("{v} ({m}; {} brackets)", g.brackets),
                (Some(v), None) => format!("{v}"),
                (None, _) if g.rank == sys.n() => "not required (rank n: the whole space)".to_string(),
                (None, _) => "not decided".to_string(),
            }),
        ]);
    }
    s.table(tgd);
    let search = search_mimo_outputs(sys, &rep.indices, sys.outputs(), 64)?;
    match &search.found {
        Some(found) => {
            let lin = brunovsky_lie::MimoLinearization::new(sys, found)?;
            let nf = lin.verify_normal_form(sys)?;
            let names: Vec<String> = found.iter().map(|h| h.to_string()).collect();
            s.prose(&format!(
                "Controllability indices {:?}; linearizing outputs ({}) with relative degrees {:?} ({}). \
                 The normal-form identity dT/dx (f + g A^-1 (v - b)) = A_c T + B_c v (chains of {:?} \
                 integrators) holds: {} ({}). Singular set of A: {}. The closed loop under u = A^-1 (v - b), \
                 v = -K z, is checked in brunovsky-control's tests against the linear chains' exact \
                 solution.",
                rep.indices,
                names.join(", "),
                lin.r,
                search.method,
                lin.r,
                nf.holds,
                nf.method,
                {
                    // is {det A = 0} empty on the region? (interval certificate with the bound values)
                    let certified = lin
                        .singular_set_certificate(sys, &region.bounds)
                        .filter(|c| c.nonzero);
                    let on_box = match &certified {
                        Some(c) => format!(
                            ": empty on the region (det A != 0 and defined there, certified by interval arithmetic over {} boxes)",
                            c.boxes_examined
                        ),
                        None => String::new(),
                    };
                    match &lin.singular_set {
                        SingularSet::Empty => "empty (det A is free of the states)".to_string(),
                        SingularSet::Zeros(e) => format!("{{det A = {e} = 0}}{on_box}"),
                        SingularSet::Large { nodes, .. } => format!("{{det A = 0}} ({nodes} DAG nodes){on_box}"),
                    }
                }
            ));
        }
        None => {
            s.prose(&format!(
                "Controllability indices {:?}; no linearizing outputs among the {} candidates tried.",
                rep.indices,
                search.tried.len()
            ));
        }
    }
    Ok(())
}

//! `brunovsky codegen --fold`: the parameters and the gain folded into the code (the library's
//! `generate_folded`, checked bit for bit against the controller in brunovsky-control's
//! `tests/codegen_folded.rs`): the same text as the library, no named constants, and the same
//! function names as without `--fold`.

use brunovsky_control::{CodegenOptions, Placement, generate_folded};
use brunovsky_sym::Lang;

mod common;
use common::text as ok;

#[test]
fn fold_prints_the_library_text_without_constants() {
    let src = ok(&[
        "codegen",
        "systems/khalil_13_1.toml",
        "--gains",
        "-2,-3",
        "--lang",
        "c",
        "--prefix",
        "k13",
        "--fold",
    ]);
    assert!(src.contains("void k13_u(const double *x, double *u)"));
    assert!(src.contains("Folded into the code: the parameters"));
    assert!(!src.contains("k13_K[") && !src.contains("k13_P_"), "{src}");
    let unfolded = ok(&[
        "codegen",
        "systems/khalil_13_1.toml",
        "--gains",
        "-2,-3",
        "--lang",
        "c",
        "--prefix",
        "k13",
    ]);
    assert!(unfolded.contains("k13_K["));
    // the same text as the library function on the same system and output
    let sys = brunovsky_plants::load_system(common::root().join("systems/khalil_13_1.toml")).unwrap();
    let h = sys.outputs()[0].clone();
    let lib = generate_folded(
        &sys,
        &h,
        &Placement::Gains(vec![-2.0, -3.0]),
        &CodegenOptions {
            lang: Lang::C,
            prefix: Some("k13".into()),
        },
    )
    .unwrap();
    assert_eq!(src.trim_end(), lib.trim_end());
}

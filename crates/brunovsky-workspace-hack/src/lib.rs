//! No code: a dependency of the binaries (`brunovsky-cli`, `brunovsky-report`) that enables the
//! features `cargo test --workspace` enables in shared dependencies, so that `cargo run -p
//! brunovsky-cli`, `cargo xtask report` and the tests build each dependency once (see this
//! crate's `Cargo.toml`; `cargo xtask features` checks it).

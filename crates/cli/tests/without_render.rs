//! A binary built without the `render` feature (`--no-default-features`) says so when asked to
//! draw, and writes nothing.
#![cfg(not(feature = "render"))]

#[test]
fn render_says_the_binary_was_built_without_it() {
    let err = generalist_cli::run([
        "generalist",
        "render",
        "--task",
        "cartpole",
        "--morph",
        "0.1,0.5",
        "--zero",
        "--out",
        "never-written.gif",
    ])
    .expect_err("a binary without rendering cannot render");
    let msg = format!("{err:#}");
    assert!(msg.contains("without rendering"), "{msg}");
    assert!(msg.contains("cargo install --path crates/cli"), "{msg}");
    assert!(!std::path::Path::new("never-written.gif").exists());
}

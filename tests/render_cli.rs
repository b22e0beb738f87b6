//! `generalist render` from the command line, headless: every task, a montage of two bodies,
//! the formats, determinism, and clear errors.
use std::fs;

mod common;

use common::generalist;

#[test]
fn every_task_renders_a_montage_headless_and_the_same_input_gives_the_same_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    // Every registry task: its default body and one well inside its global grid.
    for t in registry::Task::all() {
        let task = t.name();
        let [p1, p2] = t.info().default_body();
        let far = morph::GridSpec::new(t, registry::GridPreset::Reference)
            .point(9, 9)
            .morph;
        let (a, b) = (format!("{p1},{p2}"), format!("{},{}", far[0], far[1]));
        let (a, b) = (a.as_str(), b.as_str());
        let render = |name: &str| {
            let out = tmp.path().join(name);
            generalist(&[
                "render",
                "--task",
                task,
                "--morph",
                a,
                "--morph",
                b,
                "--zero",
                "--steps",
                "6",
                "--fps",
                "10",
                "--width",
                "48",
                "--height",
                "40",
                "--out",
                out.to_str().unwrap(),
            ])
            .unwrap_or_else(|e| panic!("{task}: {e}"));
            fs::read(&out).unwrap()
        };
        let gif = render(&format!("{task}.gif"));
        assert!(gif.starts_with(b"GIF89a"), "{task}");
        // Two panels side by side: 96 × 40 (little-endian width and height in the header).
        assert_eq!(u16::from_le_bytes([gif[6], gif[7]]), 96, "{task}");
        assert_eq!(u16::from_le_bytes([gif[8], gif[9]]), 40, "{task}");
        assert_eq!(
            gif,
            render(&format!("{task}-again.gif")),
            "{task}: not deterministic"
        );
        let png = render(&format!("{task}.png"));
        assert!(png.starts_with(b"\x89PNG\r\n\x1a\n") && png.windows(4).any(|w| w == b"acTL"));
    }
    // Frames into a directory.
    let dir = tmp.path().join("frames");
    generalist(&[
        "render",
        "--task",
        "cartpole",
        "--morph",
        "0.1,0.5",
        "--zero",
        "--steps",
        "4",
        "--width",
        "32",
        "--height",
        "24",
        "--frames",
        dir.to_str().unwrap(),
    ])
    .unwrap();
    assert!(fs::read_dir(&dir).unwrap().count() >= 2);
}

#[test]
fn render_errors_name_the_problem() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("x.avi");
    let err = generalist(&[
        "render",
        "--task",
        "cartpole",
        "--morph",
        "0.1,0.5",
        "--zero",
        "--out",
        out.to_str().unwrap(),
    ])
    .unwrap_err();
    assert!(err.contains("avi"), "{err}");
    let err = generalist(&[
        "render",
        "--task",
        "cartpole",
        "--morph",
        "0.1",
        "--zero",
        "--out",
        tmp.path().join("y.gif").to_str().unwrap(),
    ])
    .unwrap_err();
    assert!(err.contains("P1,P2"), "{err}");
}

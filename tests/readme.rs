//! The README's figure says what the command that drew it printed: its
//! caption's class and caliper b/a are those of the JSON line stored beside
//! the figure (`docs/figures/remnant_v200_theta15_2000.json`, written by the
//! command the README names). Regenerate the figure and its JSON together;
//! this test fails until the caption says what they say.

use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_readme_figure_caption_matches_its_command() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let figure = "docs/figures/remnant_v200_theta15_2000.png";
    let line = readme.lines().find(|l| l.starts_with("![") && l.contains(figure)).expect("the README shows the figure");
    let caption = &line[2..line.find("](").unwrap()];
    let json_path = "docs/figures/remnant_v200_theta15_2000.json";
    assert!(readme.contains(json_path), "the README names the command that writes {json_path}");
    let text = std::fs::read_to_string(root().join(json_path)).unwrap();
    let result: serde_json::Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    let class = result["class"].as_str().unwrap();
    let b_over_a = result["b_caliper_m"].as_f64().unwrap() / result["a_caliper_m"].as_f64().unwrap();
    let per_body = result["bodies"]["target"]["particles_requested"].as_u64().unwrap();
    for (what, expected) in [
        ("class", format!(": {class},")),
        ("caliper b/a", format!("b/a {b_over_a:.2}")),
        ("resolution", format!("({per_body} particles each)")),
        ("colouring", "coloured by the body each particle came from".to_string()),
    ] {
        assert!(caption.contains(&expected), "the caption's {what} is not `{expected}`: {caption}");
    }
    assert!(root().join(figure).exists());
}

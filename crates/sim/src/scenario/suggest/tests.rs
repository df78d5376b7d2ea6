use super::did_you_mean;
use crate::scenario::Scenario;

#[test]
fn the_nearest_key_is_suggested() {
    let m = "unknown field `horizn`, expected one of `name`, `horizon`, `steps`";
    assert_eq!(did_you_mean(m).as_deref(), Some("horizon"));
    let m = "unknown variant `maxrci`, expected one of `max-rci`, `inside-out`";
    assert_eq!(did_you_mean(m).as_deref(), Some("max-rci"));
    let m = "unknown field `x`, expected `lo` or `hi`";
    assert_eq!(did_you_mean(m), None);
    let m = "unknown field `colour`, expected one of `name`, `horizon`";
    assert_eq!(did_you_mean(m), None);
    assert_eq!(did_you_mean("missing field `steps`"), None);
}

#[test]
fn a_typo_in_a_scenario_file_names_the_nearest_key() {
    let text = Scenario::builtin_toml("paper").unwrap().replace("horizon =", "horizn =");
    let e = Scenario::from_toml_str(&text).unwrap_err().to_string();
    assert!(e.contains("unknown field `horizn`"), "{e}");
    assert!(e.contains("did you mean `horizon`?"), "{e}");
    let text = Scenario::builtin_toml("paper").unwrap().replace("period =", "perod =");
    let e = Scenario::from_toml_str(&text).unwrap_err().to_string();
    assert!(e.contains("did you mean `period`?"), "{e}");
}

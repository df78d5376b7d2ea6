use super::*;

fn campaign(grid: &str) -> R<Campaign> {
    let text =
        format!("name = \"e\"\nscenario = \"paper-scaled-cost\"\nsteps = 5\n[grid]\n{grid}\n");
    Campaign::from_toml_str(&text, None)
}

/// The estimator axis is parsed once, when the campaign is read: the cells
/// and their scenarios carry the typed model, and the tables name it.
#[test]
fn the_estimator_axis_travels_typed() {
    let c = campaign("estimator = [\"vertex\", \"zero\"]").unwrap();
    assert_eq!(c.estimators, [EstimatorSpec::Vertex {}, EstimatorSpec::Zero {}]);
    let cells = c.cells();
    let models: Vec<EstimatorSpec> = cells.iter().map(|k| k.estimator.clone()).collect();
    assert_eq!(models, c.estimators);
    assert_eq!(cells[1].label(Axis::Estimator), "zero");
    assert_eq!(c.scenario(&cells[1], None).estimator, EstimatorSpec::Zero {});
    assert_eq!(c.experiment(&cells[0], 3).unwrap().scenario().estimator, EstimatorSpec::Vertex {});
    // Without an axis, every cell has the base scenario's model.
    let c = campaign("alpha = [0.0, 1.0]").unwrap();
    assert_eq!(c.estimators, std::slice::from_ref(&c.base.estimator));
    assert!(c.cells().iter().all(|k| k.estimator == c.base.estimator));
}

#[test]
fn an_unknown_estimator_names_the_field() {
    let e = campaign("estimator = [\"uniform\", \"gauss\"]").unwrap_err();
    assert_eq!(
        e.to_string(),
        "<campaign>: field `grid.estimator[1]`: unknown estimator `gauss` (known: uniform, vertex, zero)"
    );
    let e = campaign("estimator = []").unwrap_err();
    assert_eq!(e.to_string(), "<campaign>: field `grid.estimator`: must not be empty");
}

/// The figure axes default to the axes with several values, and an unknown
/// one is named with the known ones.
#[test]
fn figure_axes() {
    let c = campaign("alpha = [0.0, 1.0]\ninitial_mode = [1, 3]").unwrap();
    assert_eq!(c.figure_axes, (Some(Axis::Alpha), Some(Axis::InitialMode)));
    let text = "name = \"e\"\nscenario = \"paper-scaled-cost\"\n[grid]\nseeds = 1\n[figures]\nx = \"beta\"\n";
    let e = Campaign::from_toml_str(text, None).unwrap_err();
    assert_eq!(
        e.to_string(),
        "<campaign>: field `figures.x`: unknown axis `beta` (known: alpha, eps_scale, delay, horizon, estimator, x0, initial_mode)"
    );
}

/// A campaign without a `[grid]` table is one cell with one seed (the
/// default of `grid.seeds` is 1 whether the table is absent or empty).
#[test]
fn a_campaign_without_a_grid_is_one_cell_of_one_seed() {
    let text = "name = \"e\"\nscenario = \"paper-scaled-cost\"\nsteps = 5\n";
    let c = Campaign::from_toml_str(text, None).unwrap();
    assert_eq!(c.spec.grid, GridSpec::default());
    assert_eq!(c.spec.grid.seeds, 1);
    assert_eq!(c.cells().len(), 1);
    let empty = campaign("").unwrap();
    assert_eq!(empty.spec.grid, c.spec.grid);
}

/// The keys serde accepts for a table, read from its unknown-field error
/// ("expected one of `a`, `b`, …").
fn accepted_keys<T: serde::de::DeserializeOwned + std::fmt::Debug>(text: &str) -> Vec<String> {
    let e = toml::from_str::<T>(text).unwrap_err().to_string();
    let tail = &e[e.find("expected").unwrap_or_else(|| panic!("{e}"))..];
    let mut keys: Vec<String> = tail.split('`').skip(1).step_by(2).map(String::from).collect();
    keys.sort();
    keys
}

/// Every key of a campaign file is in the key table of docs/campaigns.md,
/// and the table names no key the parser rejects.
#[test]
fn the_docs_list_every_campaign_key() {
    let docs =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/campaigns.md"))
            .unwrap();
    let documented = |prefix: &str| -> Vec<String> {
        let table = docs.split("| key | type | default | meaning |").nth(1).expect("the key table");
        let mut keys: Vec<String> = table
            .lines()
            .skip(2)
            .take_while(|l| l.starts_with('|'))
            .filter_map(|l| l.strip_prefix("| `"))
            .filter_map(|l| l.split('`').next())
            .filter_map(|k| {
                let k = k.trim_start_matches('[').trim_end_matches(']');
                match k.rsplit_once('.') {
                    Some((p, leaf)) if p == prefix => Some(leaf.to_string()),
                    None if prefix.is_empty() => Some(k.to_string()),
                    _ => None,
                }
            })
            .collect();
        keys.sort();
        keys
    };
    let top = "name = \"e\"\nscenario = \"x\"\nzz_unknown = 1\n";
    assert_eq!(documented(""), accepted_keys::<CampaignSpec>(top));
    assert_eq!(documented("grid"), accepted_keys::<GridSpec>("zz_unknown = 1"));
    assert_eq!(documented("controllers"), accepted_keys::<ControllersSpec>("zz_unknown = 1"));
    assert_eq!(documented("figures"), accepted_keys::<FiguresSpec>("zz_unknown = 1"));
}

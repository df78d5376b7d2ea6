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

//! One parameter catalogue: a quantity that both FMUs expose under one name (the hydraulics, the
//! arm, the mounts, the rod masses: the plant's truth and the controller's nominal model) has one
//! unit and one legal range, so that any plant the plant FMU accepts can be described to the
//! controller FMU and the other way round.

use eha::control::ControllerConfig;
use eha::plant::PlantConfig;

#[test]
fn shared_parameters_have_one_unit_and_one_range() {
    let mut shared = 0;
    for c in ControllerConfig::parameters() {
        let Some(p) = PlantConfig::parameter(c.name) else {
            continue;
        };
        shared += 1;
        assert_eq!(
            (c.unit, c.min, c.max),
            (p.unit, p.min, p.max),
            "{}: controller and plant disagree",
            c.name
        );
        // Both describe the same quantity; the controller's text only adds that it is nominal.
        let stem = p
            .description
            .split(" (actuator")
            .next()
            .unwrap_or(p.description);
        assert!(
            c.description.starts_with(stem.split(';').next().unwrap()),
            "{}: {:?} vs {:?}",
            c.name,
            c.description,
            p.description
        );
        // The defaults agree: the controller's nominal model is Table 1 / Table 2 and the
        // documented mount, like the plant.
        assert_eq!(
            (c.get)(&ControllerConfig::default()),
            (p.get)(&PlantConfig::default()),
            "{}",
            c.name
        );
    }
    // 24 hydraulic, 7 arm, 8 mount and 2 rod-mass parameters.
    assert_eq!(shared, 41);
}

//! An FMU of a model with a linear algebraic loop
//! (examples/resistor_ladder.toml): a resistance set as an FMU parameter
//! before `fmi2ExitInitializationMode` is solved anew (the instance
//! recompiles, and compilation solves the loop), so the derivatives match
//! the ladder's Thevenin closed form for the new value.

use std::path::Path;

use bondsim_fmu::instance::{Instance, Kind};
use bondsim_fmu::source::ModelSource;

/// Thevenin (voltage, resistance) of the three-stage ladder, by hand.
fn thevenin(v: f64, rs: &[f64], rp: &[f64]) -> (f64, f64) {
    let (mut vt, mut rt) = (v, 0.0);
    for (a, b) in rs.iter().zip(rp) {
        let r = rt + a;
        vt *= b / (r + b);
        rt = r * b / (r + b);
    }
    (vt, rt)
}

#[test]
fn a_resistance_set_as_an_fmu_parameter_is_solved_anew() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/resistor_ladder.toml");
    let (l, c) = (0.5, 0.02);
    for rp1 in [None, Some(0.5), Some(40.0)] {
        let mut fmu =
            Instance::new(ModelSource::model_file(&path).unwrap(), Kind::ModelExchange).unwrap();
        if let Some(r) = rp1 {
            let vr = fmu.table().vr("rp1").expect("rp1 is an FMU parameter");
            fmu.set_real(&[vr], &[r]).unwrap();
        }
        fmu.enter_initialization().unwrap();
        fmu.exit_initialization().unwrap();
        fmu.enter_continuous_time_mode().unwrap();
        let x = [0.3, 0.01]; // L.p, C.q
        fmu.set_states(&x).unwrap();
        let mut dx = [0.0; 2];
        fmu.get_derivatives(&mut dx).unwrap();
        let rp = [rp1.unwrap_or(4.0), 6.0, 8.0];
        let (vt, rt) = thevenin(12.0, &[1.0, 2.0, 3.0], &rp);
        let want = [vt - rt * x[0] / l - x[1] / c, x[0] / l];
        for i in 0..2 {
            assert!(
                (dx[i] - want[i]).abs() < 1e-12 * (1.0 + want[i].abs()),
                "rp1 = {rp1:?}: {dx:?} vs {want:?}"
            );
        }
    }
}

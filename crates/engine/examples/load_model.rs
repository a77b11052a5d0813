//! Loads and compiles one model file (what `bondsim model info` does
//! before printing), for profiling the engine alone:
//! `valgrind --tool=callgrind target/release/examples/load_model FILE`.

fn main() {
    let path = std::env::args().nth(1).expect("usage: load_model FILE");
    let file = bondsim_engine::ModelFile::load(&path).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(1)
    });
    let model = file.into_model().unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(1)
    });
    println!("{} states, {} ops", model.state_count(), model.op_count());
    std::mem::forget(model);
}

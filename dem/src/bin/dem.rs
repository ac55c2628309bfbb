//! `dem`: the particle solver program (see [`coupler::program`]):
//! `dem --connect RUN_ID` joins a coupled run, `dem run CONFIG --out DIR`
//! runs it alone.

fn main() -> std::process::ExitCode {
    coupler::program::solver_main(&coupler::program::SolverProgram {
        name: "dem",
        about: "DEM particle solver of slurry-cosim",
        connect: dem::process::connect_and_serve::<iceoryx2::prelude::ipc::Service>,
        alone: dem::process::run_alone,
        replay: dem::process::replay,
    })
}

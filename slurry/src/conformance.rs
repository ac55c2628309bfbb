//! `slurry conformance --fluid PROGRAM`: drives any fluid program through fixed exchanges
//! of the protocol (`docs/protocol.md`) and reports pass or fail per check.
//!
//! The kit plays the coupler and the particle solver itself: it creates the run's services,
//! starts `PROGRAM --connect RUN_ID` once per check (each check is its own scene), joins as
//! the particle solver, publishes the kinematics it chooses and reads the loads back. Each
//! scene also exists as a config file (`config_path` of the scene), for fluid programs that
//! read one, as ours does; a program may use the scene's numbers alone.
//!
//! Checks, each against a stated bound:
//! 1. handshake: Hello and Connect answered Ready(0), in the protocol version;
//! 2. zero particles, plane Couette: every step answered, no loads, the wall shear stress
//!    of both walls μ γ̇ (the steady linear profile, exact for any consistent scheme: 1e-9);
//! 3. one particle at rest in quiescent fluid: zero load (below 1e-9 of the Stokes drag
//!    6 π μ a U at U = 0.01 m/s);
//! 4. one particle moving at U = 0.01 m/s along -x through fluid at rest (a periodic box):
//!    after 20 steps the drag opposes the motion (F_x > 0), is within 0.3–20 × the Stokes
//!    drag (an order of magnitude: the start-up is unsteady, and the box's fluid is dragged
//!    along), and is symmetric: |F_y|, |F_z| below 1e-3 F_x, the torque below 1e-3 F_x a;
//! 5. stop: Stop answered Stopped(k), and the program exits 0;
//! 6. bad input: kinematics of the wrong length are answered Error (no crash, no hang), and
//!    the program exits non-zero;
//! 7. checkpoint and resume: a Checkpoint after step 5 of the stream scene, Stop, and a new
//!    process resumed from it (Hello with the folder) publishes the loads of step 5 again
//!    and gives the loads of step 10 of the uninterrupted run, bit for bit.

use std::path::Path;
use std::process::ExitStatus;
use std::time::{Duration, Instant};

use iceoryx2::prelude::ipc;
use slurry_protocol::link::{CouplerLink, DemLink, Role};
use slurry_protocol::messages::*;
use slurry_protocol::wait::WaitPolicy;
use slurry_protocol::{LinkError, RunId};
use slurry_scene::config::Config;
use slurry_scene::plan::Plan;

use crate::launch::{self, Solver};

/// A scene of the kit: its config text (domain 2 µm, 16³ cells, ethylene glycol,
/// dt_fluid = 9e-10 s) with `extra` keys.
fn scene_toml(y: &str, rate: f64, particles: &str) -> String {
    format!(
        r#"[domain]
size = [2e-6, 2e-6, 2e-6]
cells = [16, 16, 16]
y_boundary = "{y}"

[shear]
rate = {rate:?}

[particles]
diameter = 0.54e-6
{particles}

[time]
dt_particle = 1e-10
subcycles = 9
duration = 1e-7
average_from_strain = 0.0

[output]
fields = false
"#
    )
}

/// One run of the fluid program under the kit.
struct Session {
    link: CouplerLink<ipc::Service>,
    dem: DemLink<ipc::Service>,
    fluid: Solver,
    scene: Scene,
    mu: f64,
    rate: f64,
}

fn child_check(fluid: &mut Solver) -> impl FnMut() -> Result<(), LinkError> + '_ {
    move || match fluid {
        Solver::Process { child, .. } => match child.try_wait() {
            Ok(Some(s)) => Err(LinkError::PeerDied {
                role: "fluid".into(),
                detail: format!("the program exited ({s})"),
            }),
            _ => Ok(()),
        },
        _ => Ok(()),
    }
}

impl Session {
    /// Creates the services, starts the program, joins as the particle solver.
    fn start(
        program: &Path,
        dir: &Path,
        run: &RunId,
        name: &str,
        toml: &str,
    ) -> Result<Self, String> {
        let folder = dir.join(name);
        std::fs::create_dir_all(&folder).map_err(|e| e.to_string())?;
        let config_path = folder.join("config.toml");
        std::fs::write(&config_path, toml).map_err(|e| e.to_string())?;
        let config = Config::load(&config_path, &[]).map_err(|e| e.to_string())?;
        let plan = Plan::new(&config).map_err(|e| e.to_string())?;
        let policy = WaitPolicy {
            timeout: Some(Duration::from_secs(60)),
            ..WaitPolicy::default()
        };
        let link = CouplerLink::<ipc::Service>::create(run, policy).map_err(|e| e.to_string())?;
        let dem = DemLink::<ipc::Service>::connect(run, Role::Dem, policy, Duration::from_secs(5))
            .map_err(|e| e.to_string())?;
        let fluid = launch::spawn(program, run.as_str(), &folder.join("fluid.log"))?;
        let abs = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_owned());
        let scene = plan.scene(
            &config,
            run.value(),
            &abs(&config_path).display().to_string(),
            &abs(&folder).display().to_string(),
        );
        let mut s = Self {
            link,
            dem,
            fluid,
            scene,
            mu: config.fluid.viscosity,
            rate: config.shear.rate,
        };
        {
            let mut check = child_check(&mut s.fluid);
            s.link
                .wait_attached(Role::Fluid, Duration::from_secs(30), &mut check)
                .map_err(|e| format!("the program did not connect: {e}"))?;
        }
        Ok(s)
    }

    /// [`Self::start`] with the plane-Couette scene without particles.
    fn couette(program: &Path, dir: &Path, run: &RunId, name: &str) -> Result<Self, String> {
        Self::start(
            program,
            dir,
            run,
            name,
            &scene_toml("walls", 1e5, "count = 0"),
        )
    }

    fn command(&mut self, command: Command, want: StatusKind, step: u64) -> Result<Status, String> {
        self.send(command)?;
        self.answer(want, step)
    }

    /// Sends `command` to the program without waiting for its answer.
    fn send(&self, command: Command) -> Result<(), String> {
        self.link
            .send(Role::Fluid, command)
            .map_err(|e| e.to_string())
    }

    /// How far the walls' shear stress of `status` is from μγ̇ (relative; the larger).
    fn wall_error(&self, status: &Status) -> f64 {
        let want = self.mu * self.rate;
        status
            .diagnostics
            .wall_shear_stress
            .iter()
            .fold(0.0, |worst: f64, tau| {
                worst.max(((tau - want) / want).abs())
            })
    }

    /// The program's next status, which must be `want` of `step`.
    fn answer(&mut self, want: StatusKind, step: u64) -> Result<Status, String> {
        let mut check = child_check(&mut self.fluid);
        let s = self
            .link
            .recv_status(Role::Fluid, &mut check)
            .map_err(|e| e.to_string())?;
        match StatusKind::from_u32(s.kind) {
            Some(k) if k == want && s.step == step => {
                if s.protocol_version != PROTOCOL_VERSION {
                    return Err(format!(
                        "status in protocol version {}, expected {PROTOCOL_VERSION}",
                        s.protocol_version
                    ));
                }
                Ok(s)
            }
            Some(StatusKind::Error) => Err(format!("answered Error: {}", s.text.as_str())),
            other => Err(format!(
                "expected {want:?}({step}), got {other:?}({})",
                s.step
            )),
        }
    }

    /// Hello (with `kinematics` published first, as the particle solver does) and Connect.
    fn handshake(&mut self, kinematics: &[ParticleKinematics]) -> Result<(), String> {
        self.hello(kinematics, 0, None).map(|_| ())
    }

    /// Resuming Hello (step `k`, the checkpoint folder `path`) and Connect; returns the loads
    /// the program publishes for step k.
    fn handshake_resume(
        &mut self,
        kinematics: &[ParticleKinematics],
        k: u64,
        path: &Path,
    ) -> Result<Vec<ParticleLoad>, String> {
        self.hello(kinematics, k, Some(path))
    }

    /// Publishes `kinematics` as those of step `k`, sends Hello (at `k`, resuming from
    /// `path` if given) and Connect, and returns the loads the program published for `k`.
    fn hello(
        &mut self,
        kinematics: &[ParticleKinematics],
        k: u64,
        path: Option<&Path>,
    ) -> Result<Vec<ParticleLoad>, String> {
        let time = k as f64 * self.scene.dt_fluid;
        self.dem
            .prepare_output(kinematics.len())
            .map_err(|e| e.to_string())?;
        self.publish(k, kinematics)?;
        self.command(
            Command {
                kind: CommandKind::Hello as u32,
                step: k,
                time,
                scene: self.scene,
                path: path.map_or_else(Text::default, |p| Text::new(&p.display().to_string())),
                ..Command::default()
            },
            StatusKind::Ready,
            k,
        )?;
        self.dem.connect_input().map_err(|e| e.to_string())?;
        self.command(
            Command {
                kind: CommandKind::Connect as u32,
                ..Command::default()
            },
            StatusKind::Ready,
            k,
        )?;
        let (header, loads) = self.dem.input(k).map_err(|e| e.to_string())?;
        if header.step != k {
            return Err(format!(
                "at the start (step {k}) it published the loads of step {}",
                header.step
            ));
        }
        Ok(loads.to_vec())
    }

    /// Checkpoint at step `k` into `path` (created).
    fn checkpoint(&mut self, k: u64, path: &Path) -> Result<(), String> {
        std::fs::create_dir_all(path).map_err(|e| e.to_string())?;
        self.command(
            Command {
                kind: CommandKind::Checkpoint as u32,
                step: k,
                time: k as f64 * self.scene.dt_fluid,
                path: Text::new(&path.display().to_string()),
                ..Command::default()
            },
            StatusKind::CheckpointDone,
            k,
        )
        .map(|_| ())
    }

    /// The Advance of fluid step `k` (with the kinematics of step k-1).
    fn advance(&self, k: u64) -> Command {
        let dt = self.scene.dt_fluid;
        Command {
            kind: CommandKind::Advance as u32,
            step: k,
            time: k as f64 * dt,
            dt,
            substeps: 1,
            input_step: k - 1,
            ..Command::default()
        }
    }

    /// The loads of step `k`, which the program must have published.
    fn loads(&mut self, k: u64) -> Result<Vec<ParticleLoad>, String> {
        let (header, loads) = self.dem.input(k).map_err(|e| e.to_string())?;
        if header.step != k {
            return Err(format!("loads of step {} after step {k}", header.step));
        }
        Ok(loads.to_vec())
    }

    /// Fluid step `k` with the kinematics of step k-1 already published; returns its
    /// status and loads, then publishes `next` as the kinematics of step k.
    fn step(
        &mut self,
        k: u64,
        next: &[ParticleKinematics],
    ) -> Result<(Status, Vec<ParticleLoad>), String> {
        let s = self.command(self.advance(k), StatusKind::StepDone, k)?;
        let loads = self.loads(k)?;
        self.publish(k, next)?;
        Ok((s, loads))
    }

    /// Publishes `kinematics` as the particles' of step `k`.
    fn publish(&mut self, k: u64, kinematics: &[ParticleKinematics]) -> Result<(), String> {
        let time = k as f64 * self.scene.dt_fluid;
        self.dem
            .publish(k, time, kinematics.len(), |i| kinematics[i])
            .map_err(|e| e.to_string())
    }

    /// Stop at step `k`; the program must exit 0.
    fn stop(mut self, k: u64) -> Result<(), String> {
        self.command(
            Command {
                kind: CommandKind::Stop as u32,
                step: k,
                time: k as f64 * self.scene.dt_fluid,
                ..Command::default()
            },
            StatusKind::Stopped,
            k,
        )?;
        match wait_exit(&mut self.fluid, Duration::from_secs(10)) {
            Some(s) if s.success() => Ok(()),
            Some(s) => Err(format!("answered Stopped but exited {s}")),
            None => Err("answered Stopped but did not exit within 10 s".into()),
        }
    }
}

impl Drop for Session {
    fn drop(&mut self) {
        crate::driver::stop_quietly(&self.link);
        let _ = self.fluid.finish(Duration::from_millis(500));
    }
}

fn wait_exit(fluid: &mut Solver, limit: Duration) -> Option<ExitStatus> {
    let Solver::Process { child, .. } = fluid else {
        return None;
    };
    let t0 = Instant::now();
    while t0.elapsed() < limit {
        if let Ok(Some(s)) = child.try_wait() {
            return Some(s);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    None
}

fn particle(position: [f64; 3], velocity: [f64; 3]) -> ParticleKinematics {
    ParticleKinematics {
        id: 0,
        position,
        velocity,
        angular_velocity: [0.0; 3],
        radius: 0.27e-6,
        density: 2500.0,
    }
}

/// The Stokes drag 6 π μ a U at U = 0.01 m/s on the kit's particle, N.
fn stokes_scale(mu: f64) -> f64 {
    6.0 * std::f64::consts::PI * mu * 0.27e-6 * 0.01
}

fn check_handshake(program: &Path, dir: &Path, run: &RunId) -> Result<String, String> {
    let mut s = Session::couette(program, dir, run, "handshake")?;
    s.handshake(&[])?;
    s.stop(0)?;
    Ok(format!(
        "Hello and Connect answered Ready(0), protocol version {PROTOCOL_VERSION}"
    ))
}

fn check_couette(program: &Path, dir: &Path, run: &RunId) -> Result<String, String> {
    let mut s = Session::couette(program, dir, run, "couette")?;
    s.handshake(&[])?;
    let want = s.mu * s.rate;
    let mut worst: f64 = 0.0;
    for k in 1..=20 {
        let (st, loads) = s.step(k, &[])?;
        if !loads.is_empty() {
            return Err(format!("step {k}: {} loads for no particle", loads.len()));
        }
        worst = worst.max(s.wall_error(&st));
    }
    s.stop(20)?;
    if worst > 1e-9 {
        return Err(format!(
            "wall shear stress off μγ̇ = {want:e} Pa by {worst:.2e} (relative; bound 1e-9)"
        ));
    }
    Ok(format!(
        "20 steps; both walls at μγ̇ = {want:.4e} Pa within {worst:.1e} (bound 1e-9)"
    ))
}

fn check_at_rest(program: &Path, dir: &Path, run: &RunId) -> Result<String, String> {
    let toml = scene_toml(
        "walls",
        0.0,
        "arrangement = \"list\"\npositions = [[1e-6, 1e-6, 1e-6]]",
    );
    let mut s = Session::start(program, dir, run, "at_rest", &toml)?;
    let p = [particle([1e-6; 3], [0.0; 3])];
    s.handshake(&p)?;
    let bound = 1e-9 * stokes_scale(s.mu);
    let mut worst: f64 = 0.0;
    for k in 1..=10 {
        let (_, loads) = s.step(k, &p)?;
        let l = loads
            .first()
            .ok_or(format!("step {k}: no load for the particle"))?;
        worst = l.force.iter().fold(worst, |m, f| m.max(f.abs()));
    }
    s.stop(10)?;
    if worst > bound {
        return Err(format!(
            "load {worst:e} N on a particle at rest in fluid at rest (bound {bound:e} N)"
        ));
    }
    Ok(format!(
        "|F| = {worst:.1e} N over 10 steps (bound {bound:.1e} N)"
    ))
}

/// The stream scene: one particle moving at U = 0.01 m/s along -x through fluid at rest in
/// a periodic box; returns U and the config text.
fn stream_scene() -> (f64, String) {
    let u = 0.01;
    let toml = scene_toml(
        "periodic",
        0.0,
        &format!(
            "arrangement = \"list\"\npositions = [[1e-6, 1e-6, 1e-6]]\nvelocities = [[{:?}, 0.0, 0.0]]",
            -u
        ),
    );
    (u, toml)
}

fn check_stream(program: &Path, dir: &Path, run: &RunId) -> Result<String, String> {
    let (u, toml) = stream_scene();
    let mut s = Session::start(program, dir, run, "stream", &toml)?;
    let p = [particle([1e-6; 3], [-u, 0.0, 0.0])];
    s.handshake(&p)?;
    let mut last = ParticleLoad::default();
    // Early, while the fluid the particle drags along (nothing holds the periodic box's
    // fluid back) still moves slowly: after 20 steps (18 ns) it carries ~15 % of U.
    let steps = 20;
    for k in 1..=steps {
        let (_, loads) = s.step(k, &p)?;
        last = *loads
            .first()
            .ok_or(format!("step {k}: no load for the particle"))?;
    }
    let stokes = stokes_scale(s.mu);
    s.stop(steps)?;
    let [fx, fy, fz] = last.force;
    let torque = last.torque.iter().fold(0.0f64, |m, t| m.max(t.abs()));
    if fx.is_nan() || fx <= 0.0 {
        return Err(format!(
            "drag F_x = {fx:e} N on a particle moving along -x: it must oppose the motion (> 0)"
        ));
    }
    if !(0.3 * stokes..=20.0 * stokes).contains(&fx) {
        return Err(format!(
            "drag F_x = {fx:e} N, outside 0.3-20 x the Stokes drag {stokes:e} N"
        ));
    }
    if fy.abs().max(fz.abs()) > 1e-3 * fx || torque > 1e-3 * fx * 0.27e-6 {
        return Err(format!(
            "asymmetric load: F = [{fx:e}, {fy:e}, {fz:e}] N, torque {:?} N m (bounds 1e-3 F_x, 1e-3 F_x a)",
            last.torque
        ));
    }
    Ok(format!(
        "after {steps} steps F = [{fx:.3e}, {fy:.1e}, {fz:.1e}] N = {:.2} x Stokes; |T| = {torque:.1e} N m",
        fx / stokes
    ))
}

fn check_bad_input(program: &Path, dir: &Path, run: &RunId) -> Result<String, String> {
    let toml = scene_toml(
        "walls",
        1e5,
        "arrangement = \"list\"\npositions = [[1e-6, 1e-6, 1e-6], [0.4e-6, 1e-6, 1e-6]]",
    );
    let mut s = Session::start(program, dir, run, "bad_input", &toml)?;
    let two = [
        particle([1e-6; 3], [0.0; 3]),
        ParticleKinematics {
            id: 1,
            ..particle([0.4e-6, 1e-6, 1e-6], [0.0; 3])
        },
    ];
    s.handshake(&two)?;
    // Step 1 is regular; the kinematics published after it, read by step 2, hold one
    // record where the scene has two.
    s.step(1, &two[..1])?;
    match s.step(2, &two) {
        Ok(_) => return Err("accepted 1 kinematics record for a scene of 2 particles".into()),
        Err(e) if e.starts_with("answered Error") => {}
        Err(e) => return Err(format!("expected an Error status, got: {e}")),
    }
    match wait_exit(&mut s.fluid, Duration::from_secs(10)) {
        Some(st) if !st.success() => Ok(format!(
            "1 record for 2 particles answered Error, then exited {st}"
        )),
        Some(_) => Err("answered Error but exited 0".into()),
        None => Err("answered Error but did not exit within 10 s".into()),
    }
}

/// The bits of a load's force and torque, for bitwise comparison.
fn load_bits(loads: &[ParticleLoad]) -> Vec<u64> {
    loads
        .iter()
        .flat_map(|l| l.force.iter().chain(&l.torque).map(|x| x.to_bits()))
        .collect()
}

/// Checkpoint after step 5 of the stream scene, stop, resume a new process from it: the
/// resumed program publishes the loads of step 5 again (the parallel scheme's particles read
/// them next) and steps 6-10 give the loads of the uninterrupted run, bit for bit.
fn check_resume(program: &Path, dir: &Path, run: &RunId) -> Result<String, String> {
    let (u, toml) = stream_scene();
    let p = [particle([1e-6; 3], [-u, 0.0, 0.0])];
    let (at, end) = (5, 10);
    let path = dir.join("resume").join("checkpoint");
    let mut s = Session::start(program, dir, run, "resume", &toml)?;
    s.handshake(&p)?;
    let mut loads = Vec::new();
    for k in 1..=end {
        loads.push(s.step(k, &p)?.1);
        if k == at {
            s.checkpoint(k, &path)?;
        }
    }
    s.stop(end)?;
    // The resumed program in a session of its own (a new run, as `slurry run --resume`).
    let second = RunId::generate();
    let resumed = (|| {
        let mut s = Session::start(program, dir, &second, "resume", &toml)?;
        let again = s.handshake_resume(&p, at, &path)?;
        if load_bits(&again) != load_bits(&loads[at as usize - 1]) {
            return Err(format!(
                "resumed at step {at}, it published {again:?}, not the loads of step {at} {:?}",
                loads[at as usize - 1]
            ));
        }
        let mut last = Vec::new();
        for k in at + 1..=end {
            last = s.step(k, &p)?.1;
        }
        s.stop(end)?;
        Ok(last)
    })();
    second.remove_leftovers();
    let last = resumed?;
    if load_bits(&last) != load_bits(&loads[end as usize - 1]) {
        return Err(format!(
            "after the resume, step {end} gave {last:?}, the uninterrupted run {:?}",
            loads[end as usize - 1]
        ));
    }
    Ok(format!(
        "checkpoint at step {at}, new process resumed: the loads of step {at} published again and those of step {end} equal to the uninterrupted run's, bit for bit"
    ))
}

/// Runs every check against `program`; prints a line per check. Exit 0 if all pass.
pub fn conformance(program: &Path) -> u8 {
    let dir = std::env::temp_dir().join(format!("slurry-conformance-{}", std::process::id()));
    type Check = fn(&Path, &Path, &RunId) -> Result<String, String>;
    let checks: [(&str, Check); 8] = [
        ("handshake", check_handshake),
        ("zero particles: plane Couette", check_couette),
        ("particle at rest, fluid at rest: zero load", check_at_rest),
        (
            "particle in a uniform stream: drag sign and symmetry",
            check_stream,
        ),
        ("stop", check_handshake_then_stop),
        ("bad input: wrong record count", check_bad_input),
        (
            "checkpoint and resume: loads republished, bitwise",
            check_resume,
        ),
        (
            "Advances queued ahead, then a Stop with one in hand",
            check_queued,
        ),
    ];
    let mut failed = 0;
    for (name, check) in checks {
        let t0 = Instant::now();
        let run = RunId::generate();
        let result = check(program, &dir, &run);
        // Every node of the check is gone now (its session dropped, the program exited or
        // was killed): remove what a killed program left.
        run.remove_leftovers();
        let secs = t0.elapsed().as_secs_f64();
        match result {
            Ok(detail) => println!("PASS  {name} ({secs:.1} s): {detail}"),
            Err(why) => {
                failed += 1;
                println!("FAIL  {name} ({secs:.1} s): {why}");
            }
        }
    }
    println!(
        "{} of {} checks passed (logs in {})",
        checks.len() - failed,
        checks.len(),
        dir.display()
    );
    if failed == 0 {
        let _ = std::fs::remove_dir_all(&dir);
        0
    } else {
        crate::EXIT_FAILED
    }
}

/// Advances queued ahead, as the coupler sends them (up to `AHEAD`): each served in turn
/// once its data are in, and a Stop obeyed while the program waits for data with another
/// Advance queued (what the coupler sends when the particle solver has failed).
fn check_queued(program: &Path, dir: &Path, run: &RunId) -> Result<String, String> {
    use slurry_protocol::link::AHEAD;
    let mut s = Session::couette(program, dir, run, "queued")?;
    s.handshake(&[])?;
    for k in 1..=AHEAD {
        s.send(s.advance(k))?;
    }
    let mut worst: f64 = 0.0;
    for k in 1..=AHEAD {
        let st = s.answer(StatusKind::StepDone, k)?;
        s.loads(k)?;
        s.publish(k, &[])?;
        worst = worst.max(s.wall_error(&st));
    }
    if worst > 1e-9 {
        return Err(format!(
            "with {AHEAD} Advances queued the wall shear stress is off μγ̇ by {worst:.2e} (bound 1e-9)"
        ));
    }
    // Step AHEAD + 1 has its data, AHEAD + 2 not: the program waits with that Advance in
    // hand, and must obey the Stop that comes instead.
    let last = AHEAD + 1;
    s.send(s.advance(last))?;
    s.send(s.advance(last + 1))?;
    s.answer(StatusKind::StepDone, last)?;
    s.loads(last)?;
    s.stop(last)?;
    Ok(format!(
        "{AHEAD} Advances sent at once answered in order (walls within {worst:.1e} of μγ̇); \
         a Stop with an Advance in hand answered Stopped({last}), exit 0"
    ))
}

/// Stop after some steps: Stopped(k) and exit 0.
fn check_handshake_then_stop(program: &Path, dir: &Path, run: &RunId) -> Result<String, String> {
    let mut s = Session::couette(program, dir, run, "stop")?;
    s.handshake(&[])?;
    for k in 1..=3 {
        s.step(k, &[])?;
    }
    s.stop(3)?;
    Ok("Stop after step 3 answered Stopped(3); the program exited 0".into())
}

//! The shock problems measured as the outside checks measure them, for each scheme that runs an
//! ideal gas: Sod at PySPH's resolution (1440 particles on -1 < x < 1, t = 0.15; mean |error| of
//! density, velocity and pressure over |x| < 0.4) and the 3D Sedov blast at 32^3 to t = 0.05
//! (sL1 = mean |rho - rho_exact| / 4 over r < 0.5; the shock radius from the vertex of a parabola
//! through the peak of 0.01-wide radial density bins; the total energy change).
//!
//! A scheme name may end in `+global` or `+individual` (the stepping; default the preset's) and
//! `+ac0` (no conductivity); `SEDOV_N` sets the Sedov particle count (default the preset's 32^3), `DT_MAX` the
//! individual stepping's dt_max, `SHOW_BINS=K` prints the time bins every K steps,
//! `CFL` and `AC` set the Courant factor and the conductivity, `SET="key=value;..."` any scene
//! override as `--set` takes it (`SET="blast.width=0.8"`).
//!
//! cargo run --release --example shock_errors [-- sod|sedov] [SCHEME ...]

use blastwave::frame::Frame;
use blastwave::physics::{SchemeSpec, Stepping};
use blastwave::scene::overrides::{self, Override};
use blastwave::scene::{Scene, presets::preset};
use blastwave::solver::{RunOptions, build};

/// Prints the time bins every `every` steps (`SHOW_BINS`).
struct ShowBins {
    every: Option<u64>,
    /// The total energy at t = 0 (the reference of dE/E).
    e0: f64,
}

impl blastwave::driver::Observer for ShowBins {
    fn wants_frame(&self, step: u64, _last: bool) -> bool {
        self.every.is_some_and(|k| step > 0 && step.is_multiple_of(k))
    }
    fn observe(&mut self, sim: &dyn blastwave::solver::Sim, frame: Option<&Frame>) -> blastwave::Result<()> {
        if let Some(f) = frame {
            let d = &f.diagnostics;
            let (step, t) = (sim.steps(), sim.time());
            let e0 = self.e0;
            println!(
                "  step {step} t {t:.5} dt {:.2e} dE/E {:+.2e} active {:.4} bins (dt_max/2^k) {:?}",
                d.dt,
                (d.total - e0) / e0,
                d.active_fraction,
                f.timebins
            );
        }
        Ok(())
    }
}

fn with_scheme(mut scene: Scene, scheme: &str) -> Scene {
    let mut scheme = scheme.to_string();
    if let Some(s) = scheme.strip_suffix("+individual") {
        let dt_max = std::env::var("DT_MAX").ok().and_then(|v| v.parse().ok());
        scene.physics.stepping = Stepping::Individual { dt_max };
        scheme = s.to_string();
    } else if let Some(s) = scheme.strip_suffix("+global") {
        scene.physics.stepping = Stepping::Global;
        scheme = s.to_string();
    }
    if let Some(c) = std::env::var("CFL").ok().and_then(|v| v.parse().ok()) {
        scene.physics.cfl = c;
    }
    // `SET="key=value;key=value"`: scene overrides as `--set` takes them
    if let Ok(list) = std::env::var("SET") {
        let parsed: Vec<_> = list.split(';').filter(|t| !t.is_empty()).map(Override::parse).collect();
        let parsed: Vec<_> = parsed.into_iter().collect::<Result<_, _>>().expect("SET: key=value;key=value");
        scene = overrides::apply(&scene, &parsed).expect("SET: an override the scene takes");
    }
    let scheme = scheme.as_str();
    let SchemeSpec::Modern(p) = scene.physics.scheme else { return scene };
    // "+ac0": the same scheme without artificial conductivity
    let (name, mut p) = match scheme.strip_suffix("+ac0") {
        Some(n) => (n, blastwave::physics::schemes::modern::Params { conductivity: 0.0, ..p }),
        None => (scheme, p),
    };
    if let Some(ac) = std::env::var("AC").ok().and_then(|v| v.parse().ok()) {
        p.conductivity = ac;
    }
    scene.physics.scheme = match name {
        "pressure-energy" => SchemeSpec::PressureEnergy(p),
        _ => SchemeSpec::Modern(p),
    };
    scene
}

fn run(scene: &Scene) -> Result<(Frame, Frame, f64, u64), Box<dyn std::error::Error>> {
    let started = std::time::Instant::now();
    let cpu0 = blastwave::cputime::process_cpu_seconds();
    let mut sim = build(scene, &RunOptions::default())?;
    let first = sim.frame();
    let cpu_setup = blastwave::cputime::process_cpu_seconds() - cpu0;
    println!("  set-up (initial h, blast, first forces): CPU {cpu_setup:.2} s");
    let every = std::env::var("SHOW_BINS").ok().and_then(|v| v.parse::<u64>().ok()).filter(|&k| k > 0);
    let mut bins = ShowBins { every, e0: first.diagnostics.total };
    blastwave::driver::run(sim.as_mut(), &mut [&mut bins], &|| false)?;
    let f = sim.frame();
    let cpu = blastwave::cputime::process_cpu_seconds() - cpu0;
    println!(
        "  {} particles, {} steps, {} particle updates (global would be <= {}), CPU {cpu:.2} s, wall {:.2} s",
        f.len(),
        sim.steps(),
        f.diagnostics.updates,
        f.len() as u64 * sim.steps(),
        started.elapsed().as_secs_f64()
    );
    Ok((first, f, started.elapsed().as_secs_f64(), sim.steps()))
}

fn sod(scheme: &str) -> Result<(), Box<dyn std::error::Error>> {
    let mut scene = with_scheme(preset("sod-1d").ok_or("sod-1d")?.with_particles(1440)?, scheme);
    scene.t_end = 0.15;
    let exact = blastwave::reference::for_scene(&scene)?.ok_or("exact")?;
    let (_, f, wall, steps) = run(&scene)?;
    let at = exact.at(f.time());
    let (rho, p) = (f.density(), f.values("pressure").ok_or("pressure")?);
    let (mut e, mut n) = ([0.0; 3], 0);
    for i in 0..f.len() {
        let x = f.positions[i][0];
        if x.abs() < 0.4 {
            let s = at.state(x);
            e[0] += (rho[i] - s.density).abs();
            e[1] += (f.velocities[i][0] - s.velocity).abs();
            e[2] += (p[i] - s.pressure).abs();
            n += 1;
        }
    }
    let m = |k: usize| e[k] / n as f64;
    // the contact: the pressure is continuous there, and density-based SPH shows a blip
    let xc = blastwave::exact::RiemannProblem::sod().contact_position(f.time());
    let (mut blip, mut mean_c, mut nc) = (0.0f64, 0.0, 0);
    for i in 0..f.len() {
        let x = f.positions[i][0];
        if (x - xc).abs() < 0.05 {
            let d = (p[i] - at.state(x).pressure).abs();
            blip = blip.max(d);
            mean_c += d;
            nc += 1;
        }
    }
    println!(
        "sod-1d  {scheme:<20} N {} steps {steps} wall {wall:.2} s: mean |error| density {:.5}, velocity {:.5}, pressure {:.5}; contact (|x - x_c| < 0.05) pressure mean {:.5} max {:.5}",
        f.len(),
        m(0),
        m(1),
        m(2),
        mean_c / nc.max(1) as f64,
        blip
    );
    Ok(())
}

fn sedov(scheme: &str) -> Result<(), Box<dyn std::error::Error>> {
    let mut scene = preset("sedov-3d").ok_or("sedov-3d")?;
    if let Ok(n) = std::env::var("SEDOV_N") {
        scene = scene.with_particles(n.parse()?)?;
    }
    let mut scene = with_scheme(scene, scheme);
    scene.t_end = 0.05;
    let exact = blastwave::reference::for_scene(&scene)?.ok_or("exact")?;
    let (first, f, wall, steps) = run(&scene)?;
    let at = exact.at(f.time());
    let rho = f.density();
    let (mut sum, mut n) = (0.0, 0);
    let bins = 100;
    let (mut bsum, mut bcount) = (vec![0.0; bins], vec![0usize; bins]);
    for i in 0..f.len() {
        let r = f.coordinate(i);
        if r < 0.5 {
            sum += (rho[i] - at.density(r)).abs();
            n += 1;
        }
        let b = (r / 0.01) as usize;
        if b < bins {
            bsum[b] += rho[i];
            bcount[b] += 1;
        }
    }
    let mean: Vec<f64> = (0..bins).map(|b| if bcount[b] > 0 { bsum[b] / bcount[b] as f64 } else { 0.0 }).collect();
    let k = (1..bins - 1).max_by(|&a, &b| mean[a].total_cmp(&mean[b])).ok_or("bins")?;
    let (a, b, c) = (mean[k - 1], mean[k], mean[k + 1]);
    let curv = a - 2.0 * b + c;
    let shift = if curv < 0.0 { 0.5 * (a - c) / curv } else { 0.0 };
    let r_peak = (k as f64 + 0.5 + shift) * 0.01;
    let r_exact = exact.front(f.time()).ok_or("front")?;
    let e0 = first.diagnostics.total;
    println!(
        "sedov-3d {scheme:<20} N {} steps {steps} wall {wall:.2} s: sL1 {:.4}, shock radius {:.4} vs {:.4} ({:+.2}%), dE/E {:+.2e} (booked to u {:+.2e}), |momentum| {:.1e}",
        f.len(),
        sum / n as f64 / 4.0,
        r_peak,
        r_exact,
        100.0 * (r_peak / r_exact - 1.0),
        (f.diagnostics.total - e0) / e0,
        f.diagnostics.booked / e0,
        f.diagnostics.momentum
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let which = args.first().map(String::as_str).unwrap_or("all");
    let schemes: Vec<&str> =
        if args.len() > 1 { args[1..].iter().map(String::as_str).collect() } else { vec!["modern", "pressure-energy"] };
    for s in &schemes {
        if which == "all" || which == "sod" {
            sod(s)?;
        }
        if which == "all" || which == "sedov" {
            sedov(s)?;
        }
    }
    Ok(())
}

//! The one run loop: advances a simulation to its end and hands frames to observers (the
//! recorder, the progress bar, the snapshot writer, verify). Every run of the program and of
//! the tests goes through [`run`].

use crate::error::{Error, Result};
use crate::frame::Frame;
use crate::solver::Sim;

/// Something that watches a run.
pub trait Observer {
    /// Whether it wants the frame of the step just taken (`step` 0 is the initial state; `last`
    /// says the run has reached its end). The driver builds at most one frame a step, shared by
    /// every observer that wants it, and none when no one does.
    fn wants_frame(&self, _step: u64, _last: bool) -> bool {
        false
    }
    /// Called once for the initial state and once after every step, with the frame when
    /// [`Observer::wants_frame`] said so. An error stops the run.
    fn observe(&mut self, sim: &dyn Sim, frame: Option<&Frame>) -> Result<()>;
}

/// Shows the observers the current state (one shared frame if any of them wants it).
fn notify(sim: &dyn Sim, observers: &mut [&mut dyn Observer]) -> Result<()> {
    let (step, last) = (sim.steps(), sim.finished());
    let frame = observers.iter().any(|o| o.wants_frame(step, last)).then(|| sim.frame());
    for o in observers.iter_mut() {
        let mine = frame.as_ref().filter(|_| o.wants_frame(step, last));
        o.observe(sim, mine)?;
    }
    Ok(())
}

/// Runs `sim` to its end (t_end or its step limit), showing the observers the initial state and
/// every step. `stop` is asked before each step; when it says yes the run ends with
/// [`Error::Interrupted`]. A numerical failure ends it with that error, after the observers have
/// seen nothing more (the state is not physical).
pub fn run(sim: &mut dyn Sim, observers: &mut [&mut dyn Observer], stop: &dyn Fn() -> bool) -> Result<()> {
    notify(sim, observers)?;
    while !sim.finished() {
        if stop() {
            return Err(Error::Interrupted { step: sim.steps(), time: sim.time() });
        }
        sim.step()?;
        notify(sim, observers)?;
    }
    Ok(())
}

/// Runs `sim` to its end with no observer.
pub fn run_to_end(sim: &mut dyn Sim) -> Result<()> {
    run(sim, &mut [], &|| false)
}

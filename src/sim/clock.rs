//! The stage clock: wall time of each stage of the rate evaluation.

/// The stage of [`StageClock`] that holds the integrator's own work: its
/// updates of the state, the step-size check and the finiteness check.
pub(crate) const INTEGRATOR_STAGE: &str = "integrator and checks";

/// Wall time of each stage of the rate evaluation, accumulated over a run:
/// a lap is the time since the previous one, so the stages partition the
/// evaluation without nesting. Two clock reads per stage, nothing else.
#[derive(Clone, Debug, Default)]
pub struct StageClock {
    last: Option<std::time::Instant>,
    totals: Vec<(&'static str, f64)>,
    /// Inside [`crate::sim::Simulation::advance`]: the time between rate
    /// evaluations is the integrator's.
    pub(crate) in_step: bool,
}

impl StageClock {
    pub(crate) fn start(&mut self) {
        self.last = Some(std::time::Instant::now());
    }
    /// At the start of a rate evaluation: inside a step the time since the
    /// last stage was the integrator's (its stage updates, the step-size
    /// check); outside one it belongs to nobody.
    pub(crate) fn start_evaluation(&mut self) {
        if self.in_step {
            self.lap(INTEGRATOR_STAGE);
        } else {
            self.start();
        }
    }
    /// Close the stage `stage`: the time since the previous lap is added to it.
    pub fn lap(&mut self, stage: &'static str) {
        let now = std::time::Instant::now();
        let dt = self.last.map_or(0.0, |l| (now - l).as_secs_f64());
        self.last = Some(now);
        // Stage names are literals: the pointer test settles nearly every lap.
        match self.totals.iter_mut().find(|t| std::ptr::eq(t.0, stage) || t.0 == stage) {
            Some(t) => t.1 += dt,
            None => self.totals.push((stage, dt)),
        }
    }
    /// (stage, seconds) in the order the stages first ran.
    pub fn totals(&self) -> &[(&'static str, f64)] {
        &self.totals
    }
}

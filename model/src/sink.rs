//! Where logged rows go: `ScenarioSim::run_with` hands every logged row to a
//! [`RowSink`] as it is produced. The in-memory [`Trace`] is one sink; the CLI
//! streams to a CSV writer, the online metrics and the report's decimator.
//!
//! Every control step, logged or not, also reaches the sinks through
//! [`RowSink::control_step`]: a total variation (chattering, rotor travel) is a
//! sum over every step, and one taken over the logged rows alone under-counts
//! whatever moves faster than the rows are logged (a 6 Hz ringing logged at
//! 10 Hz halves it), so its figure would depend on `log_every`.

use std::ops::ControlFlow;

use crate::metrics::Trace;

/// Receives the logged rows of a run, in order. Each row holds the columns that
/// `ClosedLoop::columns` names, time first.
pub trait RowSink {
    /// Take one row. `ControlFlow::Break` asks the runner to stop after this row
    /// (for example because the sink could not write it).
    fn push(&mut self, row: &[f64]) -> ControlFlow<()>;

    /// Every control step, logged or not, before its row (when it is logged) is
    /// pushed: the time at the step's start and the mixer's output, the row's
    /// `U1..U4` (`wrench`) and `omega1..omega4` (`omega`). Sinks that sum over
    /// every step read it; the others ignore it.
    fn control_step(&mut self, _t: f64, _wrench: &[f64; 4], _omega: &[f64; 4]) {}
}

impl RowSink for Trace {
    fn push(&mut self, row: &[f64]) -> ControlFlow<()> {
        Trace::push(self, row);
        ControlFlow::Continue(())
    }
}

impl<S: RowSink + ?Sized> RowSink for &mut S {
    fn push(&mut self, row: &[f64]) -> ControlFlow<()> {
        (**self).push(row)
    }

    fn control_step(&mut self, t: f64, wrench: &[f64; 4], omega: &[f64; 4]) {
        (**self).control_step(t, wrench, omega)
    }
}

/// Both sinks get every row; a `Break` from either stops the run, but the other
/// still receives that row. More sinks nest: `((a, b), c)`.
impl<A: RowSink, B: RowSink> RowSink for (A, B) {
    fn push(&mut self, row: &[f64]) -> ControlFlow<()> {
        let a = self.0.push(row);
        let b = self.1.push(row);
        if a.is_break() || b.is_break() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }

    fn control_step(&mut self, t: f64, wrench: &[f64; 4], omega: &[f64; 4]) {
        self.0.control_step(t, wrench, omega);
        self.1.control_step(t, wrench, omega);
    }
}

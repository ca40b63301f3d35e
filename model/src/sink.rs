//! Where logged rows go: `ScenarioSim::run_with` hands every logged row to a
//! [`RowSink`] as it is produced. The in-memory [`Trace`] is one sink; the CLI
//! streams to a CSV writer, the online metrics and the report's decimator.

use std::ops::ControlFlow;

use crate::metrics::Trace;

/// Receives the logged rows of a run, in order. Each row holds the columns that
/// `ClosedLoop::columns` names, time first.
pub trait RowSink {
    /// Take one row. `ControlFlow::Break` asks the runner to stop after this row
    /// (for example because the sink could not write it).
    fn push(&mut self, row: &[f64]) -> ControlFlow<()>;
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
}

/// Both sinks get every row; a `Break` from either stops the run, but the other
/// still receives that row.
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
}

impl<A: RowSink, B: RowSink, C: RowSink> RowSink for (A, B, C) {
    fn push(&mut self, row: &[f64]) -> ControlFlow<()> {
        let a = self.0.push(row);
        let b = self.1.push(row);
        let c = self.2.push(row);
        if a.is_break() || b.is_break() || c.is_break() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

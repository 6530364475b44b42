//! The viewer node: every step streamed to Rerun.

use super::*;

pub(super) struct ViewerNode {
    pub(super) trace: crate::trace::TraceBuilder,
    pub(super) view: Option<crate::trace::LiveView>,
}

impl Behaviour for ViewerNode {
    fn act(&mut self, _step: u32, inputs: &Inputs) -> Result<Vec<(Port, Body)>, CosimError> {
        for (port, envelope) in inputs {
            self.trace.push(*port, envelope.clone())?;
        }
        if let Some(v) = self.view.as_mut() {
            v.update(&self.trace);
        }
        Ok(Vec::new())
    }
    fn finish(&mut self) -> Result<(), CosimError> {
        if let Some(v) = self.view.take() {
            v.finish()?;
        }
        Ok(())
    }
}

//! The tracker node: the verb machine followed through the lifted fluents.

use super::*;

pub(super) struct TrackerNode {
    pub(super) verb: Arc<dyn VerbMachine>,
    pub(super) binding: Binding,
    pub(super) lifting: Option<Lifting>,
    pub(super) node: Option<CombinedNode>,
}

impl Behaviour for TrackerNode {
    fn act(&mut self, _step: u32, inputs: &Inputs) -> Result<Vec<(Port, Body)>, CosimError> {
        let Some(Body::Fluents { words, declared }) = inputs.get(&Port::Fluents).map(|e| &e.body)
        else {
            return Err(missing(Port::Fluents));
        };
        let fluents = BitSet::from_words(words);
        let mut propositions = None;
        if let Some(decl) = declared {
            let lifting = lifting_from(decl, self.verb.as_ref(), &self.binding);
            propositions = Some(lifting.full_names(self.verb.signature()));
            self.lifting = Some(lifting);
        }
        let lifting = self
            .lifting
            .as_ref()
            .ok_or_else(|| CosimError::Protocol("fluents before their declaration".into()))?;
        // The tracker holds no world state: the combined node's state stays empty here.
        let node = match &self.node {
            None => CombinedNode::start(self.verb.as_ref(), lifting, Vec::new(), fluents)?,
            Some(n) => n.then(self.verb.as_ref(), lifting, Vec::new(), fluents)?,
        };
        let out = Body::Stage {
            observed: node.observed.words().to_vec(),
            active: node.active.to_vec(),
            outcome: node.outcome,
            heuristic: node.heuristic,
            propositions,
        };
        self.node = Some(node);
        Ok(vec![(Port::Stage, out)])
    }
}

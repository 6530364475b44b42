//! The lockstep loop: announce, wait for go, then act on each step once all its inputs are in.

use super::*;

/// Sends control messages.
pub struct ControlOutlet(Box<dyn Outlet>);

impl ControlOutlet {
    /// Opens the run's control topic for sending.
    pub fn open(bus: &mut dyn Bus) -> Result<ControlOutlet, CosimError> {
        Ok(ControlOutlet(bus.publisher(CONTROL)?))
    }
    /// Sends one control message.
    pub fn send(&mut self, message: &Control) -> Result<(), CosimError> {
        Ok(self.0.send(&encode(message)?)?)
    }
}

/// Runs one node of a graph until the run stops. Errors are reported on the control topic too,
/// so the coordinator can name the node.
pub fn run_node(graph: &Graph, name: &str, bus: &mut dyn Bus) -> Result<(), CosimError> {
    // Over zenoh the coordinator learns at once when this process dies (its liveliness token
    // goes with it), rather than from silence.
    let _presence = bus.announce(name)?;
    let mut control = ControlOutlet::open(bus)?;
    let result = drive(graph, name, bus, &mut control);
    if let Err(e) = &result {
        let _ = control.send(&Control::Failed {
            node: name.to_string(),
            error: e.to_string(),
        });
    }
    result
}

/// Where the control topic is in every node's mailbox.
const CONTROL_SLOT: usize = 0;

/// Builds the node's behaviour and steps it until the run stops.
pub(super) fn drive(
    graph: &Graph,
    name: &str,
    bus: &mut dyn Bus,
    control: &mut ControlOutlet,
) -> Result<(), CosimError> {
    let spec = graph
        .nodes
        .get(name)
        .ok_or_else(|| CosimError::Protocol(format!("the graph has no node `{name}`")))?;
    let context = RunContext::load(graph)?;
    let inputs: Vec<Port> = spec
        .kind
        .inputs()
        .iter()
        .copied()
        .filter(|&p| spec.kind != NodeKind::Viewer || graph.published_topic(p).is_some())
        .collect();
    // The control topic first, at `CONTROL_SLOT`; input `i` at slot `i + 1`.
    let mut topics = vec![CONTROL.to_string()];
    topics.extend(inputs.iter().map(|&p| graph.input_topic(name, p)));
    let mut mailbox = bus.mailbox(&topics)?;
    let mut outlets: BTreeMap<Port, Box<dyn Outlet>> = BTreeMap::new();
    for &port in spec.kind.outputs() {
        outlets.insert(port, bus.publisher(&graph.output_topic(name, port))?);
    }
    // Plugins are compiled before the node says it is ready, so step 0 is not slower than the rest.
    let mut behaviour = build(graph, name, spec, &context)?;
    let startup = Duration::from_secs_f64(graph.run.startup_timeout_s);
    let mut early = wait_for_go(name, control, mailbox.as_mut(), startup)?.into_iter();

    // The environment reads the previous step's action; everything else reads its own step.
    let lag = |p: Port| u32::from(spec.kind == NodeKind::Environment && p == Port::Action);
    let mut pending: BTreeMap<(u32, Port), Envelope> = BTreeMap::new();
    let mut step = 0u32;
    let patience = Duration::from_secs_f64(graph.run.step_timeout_s * 2.0);
    let mut last_input = Instant::now();
    let mut finished = false;
    loop {
        let needed: Vec<Port> = inputs.iter().copied().filter(|&p| step >= lag(p)).collect();
        let ready = needed
            .iter()
            .all(|&p| pending.contains_key(&(step - lag(p), p)));
        if ready && !finished && spec.kind != NodeKind::Viewer {
            let mut have = Inputs::new();
            for &p in &needed {
                if let Some(e) = pending.remove(&(step - lag(p), p)) {
                    have.insert(p, e);
                }
            }
            let ends = have
                .get(&Port::Action)
                .is_some_and(|e| matches!(e.body, Body::Action { action: None }));
            let outputs = behaviour.act(step, &have)?;
            tracing::debug!(node = name, step, outputs = outputs.len(), "acted");
            for (port, body) in outputs {
                let envelope = Envelope { step, body };
                if let Some(outlet) = outlets.get_mut(&port) {
                    outlet.send(&encode(&envelope)?)?;
                }
            }
            // After the last action nothing more comes for this node; it waits for `Stop`.
            finished = ends;
            step += 1;
            continue;
        }
        let next = match early.next() {
            Some(m) => Some(m),
            None => mailbox.recv(Duration::from_millis(200))?,
        };
        match next {
            Some((CONTROL_SLOT, bytes)) => {
                if let Some(Control::Stop) = crate::wire::accept::<Control>(&bytes, CONTROL) {
                    behaviour.finish()?;
                    return Ok(());
                }
            }
            Some((i, bytes)) => {
                last_input = Instant::now();
                let port = inputs[i - 1];
                let Some(envelope) = crate::wire::accept::<Envelope>(&bytes, &topics[i]) else {
                    continue;
                };
                tracing::debug!(node = name, topic = %topics[i], step = envelope.step, "received");
                if spec.kind == NodeKind::Viewer {
                    // A viewer shows each message as it comes; it never holds the run back.
                    let step = envelope.step;
                    behaviour.act(step, &Inputs::from([(port, envelope)]))?;
                } else {
                    pending.insert((envelope.step, port), envelope);
                }
            }
            None if last_input.elapsed() > patience => {
                return Err(CosimError::Protocol(format!(
                    "no input for step {step} in {:.0} s (waiting on {})",
                    patience.as_secs_f64(),
                    needed
                        .iter()
                        .filter(|&&p| !pending.contains_key(&(step - lag(p), p)))
                        .map(|&p| graph.input_topic(name, p))
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            }
            None => {}
        }
    }
}

/// Announces the node until the coordinator says go (announcements repeat: a transport may
/// still be connecting when the first one is sent). Data that arrives first (a faster node
/// already started) is returned, not dropped.
pub(super) fn wait_for_go(
    name: &str,
    control: &mut ControlOutlet,
    mailbox: &mut dyn Mailbox,
    startup: Duration,
) -> Result<Vec<(usize, Vec<u8>)>, CosimError> {
    let mut early = Vec::new();
    let started = Instant::now();
    loop {
        control.send(&Control::Ready {
            node: name.to_string(),
        })?;
        let until = Instant::now() + Duration::from_millis(100);
        while Instant::now() < until {
            match mailbox.recv(Duration::from_millis(20))? {
                Some((CONTROL_SLOT, bytes)) => {
                    match crate::wire::accept::<Control>(&bytes, CONTROL) {
                        Some(Control::Go) => return Ok(early),
                        Some(Control::Stop) => {
                            return Err(CosimError::Protocol("stopped before the start".into()))
                        }
                        _ => {}
                    }
                }
                Some(data) => early.push(data),
                None => {}
            }
        }
        if started.elapsed() > startup {
            return Err(CosimError::Protocol(format!(
                "the coordinator did not start the run within the graph's startup_timeout_s \
                 ({:.0} s)",
                startup.as_secs_f64()
            )));
        }
    }
}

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
    let teaching = graph.teach.is_some();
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
    let startup = Duration::from_secs_f64(graph.run.startup_timeout_s);
    // One plugin loader for the node's whole life: a teaching graph's node rebuilds its part for
    // every episode from the components it has loaded.
    let mut part = EpisodePart {
        graph,
        name,
        spec,
        plugins: plugins_for(spec),
    };
    // A run of one execution builds its part from the graph and waits for `Go`; a teaching
    // graph's node joins, then builds its part for each episode the coordinator hands it.
    let (mut behaviour, mut episode, early) = if teaching {
        let Some(first) = join(name, control, mailbox.as_mut(), startup)? else {
            return Ok(());
        };
        let Some((behaviour, early)) = part.prepare(&first, control, mailbox.as_mut(), startup)?
        else {
            return Ok(());
        };
        (behaviour, first.episode, early)
    } else {
        let context = RunContext::load(graph)?;
        // Plugins are compiled before the node says it is ready, so step 0 is not slower than
        // the rest.
        let behaviour = build(graph, name, spec, &context, None, &mut part.plugins)?;
        (
            behaviour,
            0,
            wait_for_go(name, control, mailbox.as_mut(), startup)?,
        )
    };
    let mut early = early.into_iter();
    // A viewer shows each message as it comes and a learner learns each lesson as it comes:
    // neither is held to the steps.
    let reactive = matches!(spec.kind, NodeKind::Viewer | NodeKind::Learner);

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
        if ready && !finished && !reactive {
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
            publish(&mut outlets, step, episode, outputs)?;
            // After the last action nothing more comes for this node; it waits for `Stop` (or,
            // teaching, the next episode), patient from now.
            finished = ends;
            if ends {
                last_input = Instant::now();
            }
            step += 1;
            continue;
        }
        let next = match early.next() {
            Some(m) => Some(m),
            None => mailbox.recv(Duration::from_millis(200))?,
        };
        match next {
            Some((CONTROL_SLOT, bytes)) => match crate::wire::accept::<Control>(&bytes, CONTROL) {
                Some(Control::Stop) => {
                    behaviour.finish()?;
                    return Ok(());
                }
                // The next teaching episode (repeats of the current one are ignored).
                Some(Control::Episode(next)) if teaching && next.episode != episode => {
                    behaviour.finish()?;
                    let Some((built, data)) =
                        part.prepare(&next, control, mailbox.as_mut(), startup)?
                    else {
                        return Ok(());
                    };
                    behaviour = built;
                    early = data.into_iter();
                    episode = next.episode;
                    pending.clear();
                    step = 0;
                    finished = false;
                    last_input = Instant::now();
                }
                _ => {}
            },
            Some((i, bytes)) => {
                last_input = Instant::now();
                let port = inputs[i - 1];
                let Some(envelope) = crate::wire::accept::<Envelope>(&bytes, &topics[i]) else {
                    continue;
                };
                if envelope.episode != episode {
                    tracing::debug!(node = name, topic = %topics[i], episode = envelope.episode, "dropped a message of another episode");
                    continue;
                }
                tracing::debug!(node = name, topic = %topics[i], step = envelope.step, "received");
                if reactive {
                    let step = envelope.step;
                    let outputs = behaviour.act(step, &Inputs::from([(port, envelope)]))?;
                    publish(&mut outlets, step, episode, outputs)?;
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

/// A teaching graph's node joins: it announces itself until the coordinator says go, then
/// waits for the first episode. `None` when the run stops first.
fn join(
    name: &str,
    control: &mut ControlOutlet,
    mailbox: &mut dyn Mailbox,
    startup: Duration,
) -> Result<Option<EpisodeSpec>, CosimError> {
    // Nothing but control messages matters before an episode is built.
    wait_for_go(name, control, mailbox, startup)?;
    let started = Instant::now();
    loop {
        if let Some((CONTROL_SLOT, bytes)) = mailbox.recv(Duration::from_millis(100))? {
            match crate::wire::accept::<Control>(&bytes, CONTROL) {
                Some(Control::Episode(e)) => return Ok(Some(e)),
                Some(Control::Stop) => return Ok(None),
                _ => {}
            }
        }
        if started.elapsed() > startup {
            return Err(CosimError::Protocol(format!(
                "no episode from the coordinator within the graph's startup_timeout_s ({:.0} s)",
                startup.as_secs_f64()
            )));
        }
    }
}

/// Sends a node's outputs for `step` of `episode`, each on its port's topic.
fn publish(
    outlets: &mut BTreeMap<Port, Box<dyn Outlet>>,
    step: u32,
    episode: u32,
    outputs: Vec<(Port, Body)>,
) -> Result<(), CosimError> {
    for (port, body) in outputs {
        let envelope = Envelope {
            step,
            episode,
            body,
        };
        if let Some(outlet) = outlets.get_mut(&port) {
            outlet.send(&encode(&envelope)?)?;
        }
    }
    Ok(())
}

/// Data that came before a node started acting, kept for it (a faster node may already have
/// started).
type Early = Vec<(usize, Vec<u8>)>;

/// Sends `announcement` every 100 ms (a transport may still be connecting when the first is
/// sent) until the coordinator answers with a control message `answered` accepts, keeping any
/// data that arrives first. `None` when the run stops instead; an error after the graph's
/// startup timeout, saying the coordinator did not start `what`.
fn announce_until(
    announcement: &Control,
    answered: impl Fn(&Control) -> bool,
    what: &str,
    control: &mut ControlOutlet,
    mailbox: &mut dyn Mailbox,
    startup: Duration,
) -> Result<Option<Early>, CosimError> {
    let mut early = Vec::new();
    let started = Instant::now();
    loop {
        control.send(announcement)?;
        let until = Instant::now() + Duration::from_millis(100);
        while Instant::now() < until {
            match mailbox.recv(Duration::from_millis(20))? {
                Some((CONTROL_SLOT, bytes)) => {
                    match crate::wire::accept::<Control>(&bytes, CONTROL) {
                        Some(Control::Stop) => return Ok(None),
                        Some(c) if answered(&c) => return Ok(Some(early)),
                        _ => {}
                    }
                }
                Some(data) => early.push(data),
                None => {}
            }
        }
        if started.elapsed() > startup {
            return Err(CosimError::Protocol(format!(
                "the coordinator did not start {what} within the graph's startup_timeout_s \
                 ({:.0} s)",
                startup.as_secs_f64()
            )));
        }
    }
}

/// Announces the node until the coordinator says go.
pub(super) fn wait_for_go(
    name: &str,
    control: &mut ControlOutlet,
    mailbox: &mut dyn Mailbox,
    startup: Duration,
) -> Result<Early, CosimError> {
    let ready = Control::Ready {
        node: name.to_string(),
    };
    announce_until(
        &ready,
        |c| matches!(c, Control::Go),
        "the run",
        control,
        mailbox,
        startup,
    )?
    .ok_or_else(|| CosimError::Protocol("stopped before the start".into()))
}

/// A node's part built for an episode, and the data that came before the episode started.
type Prepared = (Box<dyn Behaviour>, Early);

/// A teaching graph's node for one episode: its part built (the episode's scenario and seed,
/// the verb as learned so far) with the node's own plugin loader, then announced until the
/// coordinator starts the episode. `None` when the run stops first.
struct EpisodePart<'a> {
    graph: &'a Graph,
    name: &'a str,
    spec: &'a NodeSpec,
    plugins: Plugins,
}

impl EpisodePart<'_> {
    fn prepare(
        &mut self,
        episode: &EpisodeSpec,
        control: &mut ControlOutlet,
        mailbox: &mut dyn Mailbox,
        startup: Duration,
    ) -> Result<Option<Prepared>, CosimError> {
        let context = RunContext::episode(self.graph, episode)?;
        let mut seeded = self.graph.clone();
        seeded.run.seed = episode.seed;
        let behaviour = build(
            &seeded,
            self.name,
            self.spec,
            &context,
            Some(episode),
            &mut self.plugins,
        )?;
        let prepared = Control::Prepared {
            node: self.name.to_string(),
            episode: episode.episode,
        };
        let k = episode.episode;
        let early = announce_until(
            &prepared,
            |c| matches!(c, Control::Start { episode } if *episode == k),
            &format!("episode {k}"),
            control,
            mailbox,
            startup,
        )?;
        Ok(early.map(|early| (behaviour, early)))
    }
}

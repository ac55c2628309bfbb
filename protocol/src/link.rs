//! Endpoints of the three roles over iceoryx2 publish-subscribe and events.
//!
//! Services of one run (all named `slurry/<run id>/...`, all carrying the
//! protocol version attribute):
//!
//! | service | payload | publisher | subscribers |
//! |---|---|---|---|
//! | `kinematics` | `[ParticleKinematics]` + `MessageHeader` | dem | fluid, coupler (recorder) |
//! | `loads` | `[ParticleLoad]` + `MessageHeader` | fluid | dem, coupler (recorder) |
//! | `control/<role>` | `Command` | coupler | that solver |
//! | `status/<role>` | `Status` | that solver | coupler |
//! | `wake/<role>` (event) | - | anyone sending to that role | that role |
//!
//! Every sender notifies the receiver's `wake/<role>` event after sending; the
//! receiver waits with [`crate::wait::WaitPolicy`] (spin, then block on the
//! event, checking its peers' liveness between blocks).
//!
//! The endpoints are generic over the iceoryx2 service kind: `ipc::Service`
//! for separate processes (`--transport shm`) and `local::Service` for the
//! three roles as threads of one process (`--transport local`).

use std::collections::VecDeque;
use std::fmt::Debug;
use std::time::{Duration, Instant};

use iceoryx2::node::{Node, NodeView};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;

use crate::error::LinkError;
use crate::messages::*;
use crate::run_id::RunId;
use crate::wait::{WaitMode, WaitPolicy, wait_for};

/// The three roles of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Role {
    /// The coupler (`slurry`): owns the clock.
    Coupler,
    /// The particle solver (`dem`).
    Dem,
    /// The fluid solver (`fluid` or another program speaking the protocol).
    Fluid,
}

impl Role {
    /// The role's name, used in service and node names.
    pub fn name(self) -> &'static str {
        match self {
            Self::Coupler => "coupler",
            Self::Dem => "dem",
            Self::Fluid => "fluid",
        }
    }
}

impl std::fmt::Display for Role {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Creates the node of `role` for `run`, with iceoryx2's own signal handling
/// off (the programs handle SIGINT/SIGTERM themselves), after removing the
/// resources of dead nodes of this run.
pub fn create_node<S: Service>(run: &RunId, role: Role) -> Result<Node<S>, LinkError> {
    let mut config = run.iceoryx_config()?;
    if in_process::<S>() {
        // See `cleanup_dead_nodes`: iceoryx2's own cleanup at node creation,
        // destruction and service open would tear down the other threads'
        // live nodes.
        config.global.node.cleanup_dead_nodes_on_creation = false;
        config.global.node.cleanup_dead_nodes_on_destruction = false;
        config.global.service.cleanup_dead_nodes_on_open = false;
    }
    let name = NodeName::new(role.name()).map_err(|e| LinkError::iox("node name", e))?;
    let node = NodeBuilder::new()
        .name(&name)
        .config(&config)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<S>()
        .map_err(|e| LinkError::iox("creating the node", e))?;
    cleanup_dead_nodes(&node);
    Ok(node)
}

/// Removes the run's shared memory and iceoryx2 folder if no node of the
/// run is alive any more.
fn remove_if_abandoned<S: Service>(run: &RunId) {
    let Ok(config) = run.iceoryx_config() else {
        return;
    };
    let mut alive = false;
    let listed = Node::<S>::list(&config, |state| {
        alive |= matches!(state, NodeState::Alive(_));
        CallbackProgression::Continue
    });
    if listed.is_ok() && !alive && !in_process::<S>() {
        run.remove_leftovers();
    }
}

/// Whether `S` is one of iceoryx2's in-process service kinds (`local`,
/// `local_threadsafe`), whose nodes all live and die with this process.
pub fn in_process<S: Service>() -> bool {
    std::any::type_name::<S>().contains("::local")
}

/// Removes the resources of dead nodes of the run. Skipped for in-process
/// services: there iceoryx2 0.10 reports the nodes of other threads as dead
/// and cleaning would tear down their live ports (measured here: the
/// data-plane exchange then loses every sample).
fn cleanup_dead_nodes<S: Service>(node: &Node<S>) {
    if !in_process::<S>() {
        node.try_cleanup_dead_nodes();
    }
}

/// Whether the node of `role` of this run is alive: `Ok(true)` alive,
/// `Ok(false)` never seen or exited cleanly, `Err` if it died (and its
/// resources are then removed).
pub fn node_alive<S: Service>(node: &Node<S>, role: Role) -> Result<bool, LinkError> {
    let mut alive = false;
    let mut dead = false;
    Node::<S>::list(node.config(), |state| {
        let named = |details: &Option<iceoryx2::node::NodeDetails>| {
            details
                .as_ref()
                .is_some_and(|d| d.name().as_str() == role.name())
        };
        match &state {
            NodeState::Alive(view) if named(NodeView::details(view)) => alive = true,
            NodeState::Dead(view) if named(NodeView::details(view)) => dead = true,
            _ => {}
        }
        CallbackProgression::Continue
    })
    .map_err(|e| LinkError::iox("listing the nodes of the run", e))?;
    if in_process::<S>() {
        // A thread's node may be listed as dead while it runs (see
        // `cleanup_dead_nodes`); in-process, a listed node is a live one.
        return Ok(alive || dead);
    }
    if dead && !alive {
        node.try_cleanup_dead_nodes();
        return Err(LinkError::PeerDied {
            role: role.name().to_owned(),
            detail: "its process ended without closing its endpoints (killed or crashed)".into(),
        });
    }
    Ok(alive)
}

/// Opens (or creates) a publish-subscribe service with the run's QoS and
/// checks its protocol version attribute against `version`.
///
/// `subscribers` and `publishers` are the maximum port counts. A version
/// mismatch gives [`LinkError::VersionMismatch`] naming both versions.
pub fn open_pubsub<S: Service, T: Debug + ZeroCopySend + 'static>(
    node: &Node<S>,
    name: &ServiceName,
    version: u32,
    publishers: usize,
    subscribers: usize,
) -> Result<PubSubFactory<S, T, ()>, LinkError> {
    let open = || {
        node.service_builder(name)
            .publish_subscribe::<T>()
            .max_publishers(publishers)
            .max_subscribers(subscribers)
            .subscriber_max_buffer_size(CONTROL_QUEUE)
            .subscriber_max_borrowed_samples(2)
            .history_size(1)
            .enable_safe_overflow(true)
            .open_or_create_with_attributes(&version_verifier(version)?)
            .map_err(|e| (format!("{e:?}"), matches!(e, iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError::IncompatibleAttributes))))
    };
    retry_open(
        node,
        name,
        version,
        MessagingPattern::PublishSubscribe,
        open,
    )
}

/// Steps whose Advances the coupler sends ahead of the answers it has: each solver then
/// finds its next commands queued and starts each step the moment its partner's data
/// arrives, and the coupler, woken only when a solver runs short ([`LOW_WATER`]), takes
/// the answers in bursts instead of a wake-up per status (`docs/protocol.md`). One while
/// the coupler records a trace, whose data taps keep only the newest samples.
pub const AHEAD: u64 = 8;

/// The coupler sends [`AHEAD`] steps ahead only while a step takes less than this on
/// average, one ahead otherwise: a termination request lets the steps sent finish before
/// the checkpoint, and within its 30 s (`slurry run`) these take at most 0.1 s.
pub const AHEAD_UNDER: Duration = Duration::from_millis(10);

/// A solver wakes the coupler with a step's answer only when it then holds fewer than this
/// many Advances (or for any answer but a step done): the coupler sleeps through the
/// others, which wait queued for it, and sends the next commands when woken.
pub const LOW_WATER: usize = 3;

/// Messages a command or status queue holds: the Advances sent ahead, a Stop and slack
/// (a full queue drops its oldest message, `enable_safe_overflow`).
const CONTROL_QUEUE: usize = 2 * AHEAD as usize;

/// As [`open_pubsub`] for a slice service with a [`MessageHeader`].
pub fn open_slices<S: Service, T: Debug + ZeroCopySend + 'static>(
    node: &Node<S>,
    name: &ServiceName,
    version: u32,
    subscribers: usize,
) -> Result<PubSubFactory<S, [T], MessageHeader>, LinkError> {
    let open = || {
        node.service_builder(name)
            .publish_subscribe::<[T]>()
            .user_header::<MessageHeader>()
            .max_publishers(1)
            .max_subscribers(subscribers)
            .subscriber_max_buffer_size(2)
            .subscriber_max_borrowed_samples(2)
            .history_size(1)
            .enable_safe_overflow(true)
            .open_or_create_with_attributes(&version_verifier(version)?)
            .map_err(|e| (format!("{e:?}"), matches!(e, iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError::IncompatibleAttributes))))
    };
    retry_open(
        node,
        name,
        version,
        MessagingPattern::PublishSubscribe,
        open,
    )
}

fn open_event<S: Service>(
    node: &Node<S>,
    name: &ServiceName,
    version: u32,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<S>, LinkError> {
    let open = || {
        node.service_builder(name)
            .event()
            .max_notifiers(4)
            .max_listeners(2)
            .open_or_create_with_attributes(&version_verifier(version)?)
            .map_err(|e| (format!("{e:?}"), matches!(e, iceoryx2::service::builder::event::EventOpenOrCreateError::EventOpenError(iceoryx2::service::builder::event::EventOpenError::IncompatibleAttributes))))
    };
    retry_open(node, name, version, MessagingPattern::Event, open)
}

fn version_verifier(version: u32) -> Result<AttributeVerifier, (String, bool)> {
    let key = VERSION_ATTRIBUTE
        .try_into()
        .map_err(|e| (format!("{e:?}"), false))?;
    let value = version
        .to_string()
        .as_str()
        .try_into()
        .map_err(|e| (format!("{e:?}"), false))?;
    AttributeVerifier::new()
        .require(&key, &value)
        .map_err(|e| (format!("{e:?}"), false))
}

/// Runs `open`, retrying transient failures (concurrent creation or cleanup,
/// iceoryx2 #1578) for up to 2 s; an attribute mismatch is turned into a
/// [`LinkError::VersionMismatch`] that names the existing service's version.
fn retry_open<S: Service, F, R>(
    node: &Node<S>,
    name: &ServiceName,
    version: u32,
    pattern: MessagingPattern,
    mut open: F,
) -> Result<R, LinkError>
where
    F: FnMut() -> Result<R, (String, bool)>,
{
    let start = Instant::now();
    loop {
        match open() {
            Ok(r) => return Ok(r),
            Err((_, true)) => {
                let theirs =
                    existing_version::<S>(node, name, pattern).unwrap_or_else(|| "none".into());
                return Err(LinkError::VersionMismatch {
                    service: name.as_str().to_owned(),
                    theirs,
                    ours: version,
                });
            }
            Err((detail, false)) => {
                if start.elapsed() > Duration::from_secs(2) {
                    return Err(LinkError::Transport {
                        context: format!("opening service '{}'", name.as_str()),
                        detail,
                    });
                }
                cleanup_dead_nodes(node);
                std::thread::sleep(Duration::from_millis(20));
            }
        }
    }
}

/// The protocol version attribute of an existing service, if readable.
fn existing_version<S: Service>(
    node: &Node<S>,
    name: &ServiceName,
    pattern: MessagingPattern,
) -> Option<String> {
    let details = S::details(name, node.config(), pattern).ok()??;
    let key = VERSION_ATTRIBUTE.try_into().ok()?;
    let attributes = details.static_details.attributes();
    attributes.key_value(&key, 0).map(|v| v.to_string())
}

fn notifier<S: Service>(node: &Node<S>, run: &RunId, to: Role) -> Result<Notifier<S>, LinkError> {
    let name = run.service_name(&format!("wake/{}", to.name()))?;
    open_event(node, &name, PROTOCOL_VERSION)?
        .notifier_builder()
        .create()
        .map_err(|e| LinkError::iox("creating a notifier", e))
}

fn listener<S: Service>(node: &Node<S>, run: &RunId, me: Role) -> Result<Listener<S>, LinkError> {
    let name = run.service_name(&format!("wake/{}", me.name()))?;
    open_event(node, &name, PROTOCOL_VERSION)?
        .listener_builder()
        .create()
        .map_err(|e| LinkError::iox("creating a listener", e))
}

fn send_value<S: Service, T: Debug + ZeroCopySend + Copy>(
    publisher: &Publisher<S, T, ()>,
    wake: Option<&Notifier<S>>,
    value: T,
) -> Result<(), LinkError> {
    publisher
        .send_copy(value)
        .map_err(|e| LinkError::iox("sending a message", e))?;
    // A failed wake-up only means the receiver is gone; the liveness checks report that.
    if let Some(w) = wake {
        notify_ignore(w);
    }
    Ok(())
}

fn notify_ignore<S: Service>(n: &Notifier<S>) {
    let _ = n.notify();
}

/// Which solver a coupler port talks to.
const SOLVERS: [Role; 2] = [Role::Dem, Role::Fluid];

fn solver_index(role: Role) -> usize {
    match role {
        Role::Dem => 0,
        Role::Fluid => 1,
        Role::Coupler => panic!("the coupler is not a solver"),
    }
}

/// The two data services, held by the coupler (which creates them and will
/// read them as a recorder).
type DataServices<S> = (
    PubSubFactory<S, [ParticleKinematics], MessageHeader>,
    PubSubFactory<S, [ParticleLoad], MessageHeader>,
);

/// The coupler's endpoints: a control publisher and a status subscriber per
/// solver, a notifier per solver, and its own wake-up listener.
pub struct CouplerLink<S: Service> {
    node: Node<S>,
    run: RunId,
    control: Vec<Publisher<S, Command, ()>>,
    control_services: Vec<PubSubFactory<S, Command, ()>>,
    status: Vec<Subscriber<S, Status, ()>>,
    wake_solver: Vec<Notifier<S>>,
    wake: Listener<S>,
    _data: DataServices<S>,
    /// Extra readers of the data services, to record a trace ([`Self::tap_data`]).
    taps: Option<Taps<S>>,
    policy: WaitPolicy,
}

struct Taps<S: Service> {
    kinematics: Subscriber<S, [ParticleKinematics], MessageHeader>,
    loads: Subscriber<S, [ParticleLoad], MessageHeader>,
}

/// A data sample read by the coupler's taps.
#[derive(Debug)]
pub enum Tapped<'a> {
    /// The particle solver's kinematics.
    Kinematics(MessageHeader, &'a [ParticleKinematics]),
    /// The fluid solver's loads.
    Loads(MessageHeader, &'a [ParticleLoad]),
}

impl<S: Service> CouplerLink<S> {
    /// Creates the coupler node and every service of the run. The solvers
    /// join only once the last one (`control/<role>`) exists, so no service
    /// is ever created by two parties at once (a race that can leave two
    /// instances of one in-process service).
    pub fn create(run: &RunId, policy: WaitPolicy) -> Result<Self, LinkError> {
        let node = create_node::<S>(run, Role::Coupler)?;
        let wake = listener(&node, run, Role::Coupler)?;
        let data = (
            open_slices::<S, ParticleKinematics>(
                &node,
                &run.service_name("kinematics")?,
                PROTOCOL_VERSION,
                3,
            )?,
            open_slices::<S, ParticleLoad>(
                &node,
                &run.service_name("loads")?,
                PROTOCOL_VERSION,
                3,
            )?,
        );
        let mut control = Vec::new();
        let mut control_services = Vec::new();
        let mut status = Vec::new();
        let mut wake_solver = Vec::new();
        for role in SOLVERS {
            wake_solver.push(notifier(&node, run, role)?);
            let s = open_pubsub::<S, Status>(
                &node,
                &run.service_name(&format!("status/{}", role.name()))?,
                PROTOCOL_VERSION,
                1,
                2,
            )?;
            status.push(
                s.subscriber_builder()
                    .create()
                    .map_err(|e| LinkError::iox("creating the status subscriber", e))?,
            );
        }
        for role in SOLVERS {
            let c = open_pubsub::<S, Command>(
                &node,
                &run.service_name(&format!("control/{}", role.name()))?,
                PROTOCOL_VERSION,
                1,
                2,
            )?;
            control.push(
                c.publisher_builder()
                    .create()
                    .map_err(|e| LinkError::iox("creating the control publisher", e))?,
            );
            control_services.push(c);
        }
        Ok(Self {
            node,
            run: run.clone(),
            control,
            control_services,
            status,
            wake_solver,
            wake,
            _data: data,
            taps: None,
            policy,
        })
    }

    /// Subscribes the coupler to both data services as an extra reader (to record a
    /// trace). Call before the solvers attach, and drain with [`Self::drain_taps`] after
    /// every step: the readers keep the 2 newest samples.
    pub fn tap_data(&mut self) -> Result<(), LinkError> {
        let e = |x| LinkError::iox("creating a data tap", x);
        self.taps = Some(Taps {
            kinematics: self._data.0.subscriber_builder().create().map_err(e)?,
            loads: self._data.1.subscriber_builder().create().map_err(e)?,
        });
        Ok(())
    }

    /// Takes the wake-ups of the coupler's event that are pending, and returns how many
    /// there were (for tests of who wakes the coupler when).
    pub fn take_wakeups(&self) -> Result<usize, LinkError> {
        let mut n = 0;
        self.wake
            .try_wait(|_| n += 1)
            .map_err(|e| LinkError::iox("reading the coupler's wake-ups", e))?;
        Ok(n)
    }

    /// Whether the coupler reads the data services too ([`Self::tap_data`]).
    pub fn tapping(&self) -> bool {
        self.taps.is_some()
    }

    /// Hands every data sample the taps hold, oldest first, to `f` (nothing without
    /// [`Self::tap_data`]).
    pub fn drain_taps(&self, f: &mut dyn FnMut(Tapped<'_>)) -> Result<(), LinkError> {
        let Some(t) = &self.taps else {
            return Ok(());
        };
        let e = |x| LinkError::iox("reading a data tap", x);
        while let Some(s) = t.kinematics.receive().map_err(e)? {
            f(Tapped::Kinematics(*s.user_header(), s.payload()));
        }
        while let Some(s) = t.loads.receive().map_err(e)? {
            f(Tapped::Loads(*s.user_header(), s.payload()));
        }
        Ok(())
    }

    /// The run this link belongs to.
    pub fn run(&self) -> &RunId {
        &self.run
    }

    /// The iceoryx2 node (for liveness checks).
    pub fn node(&self) -> &Node<S> {
        &self.node
    }

    /// Publishers and subscribers connected to the kinematics and the loads
    /// services (diagnostics).
    pub fn data_ports(&self) -> [(usize, usize); 2] {
        let k = self._data.0.dynamic_config();
        let l = self._data.1.dynamic_config();
        [
            (k.number_of_publishers(), k.number_of_subscribers()),
            (l.number_of_publishers(), l.number_of_subscribers()),
        ]
    }

    /// Whether `role` has attached (its control subscriber exists).
    pub fn attached(&self, role: Role) -> bool {
        self.control_services[solver_index(role)]
            .dynamic_config()
            .number_of_subscribers()
            > 0
    }

    /// Waits until `role` attached, calling `check` (liveness, progress
    /// messages) between waits; gives up after `timeout`.
    pub fn wait_attached(
        &self,
        role: Role,
        timeout: Duration,
        check: &mut dyn FnMut() -> Result<(), LinkError>,
    ) -> Result<(), LinkError> {
        let start = Instant::now();
        while !self.attached(role) {
            check()?;
            if start.elapsed() > timeout {
                return Err(LinkError::Timeout {
                    what: format!("the {role} solver to connect"),
                    seconds: timeout.as_secs_f64(),
                });
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        Ok(())
    }

    /// Sends a command to `role` and wakes it.
    pub fn send(&self, role: Role, command: Command) -> Result<(), LinkError> {
        let i = solver_index(role);
        send_value(&self.control[i], Some(&self.wake_solver[i]), command)
    }

    /// Waits for the next status of `role`; `check` is called between blocking
    /// waits and should fail when a peer is dead.
    pub fn recv_status(
        &self,
        role: Role,
        check: &mut dyn FnMut() -> Result<(), LinkError>,
    ) -> Result<Status, LinkError> {
        self.recv_status_with(role, check, false)
    }

    /// [`Self::recv_status`]; `patient`: nothing waits on this answer (the solvers have
    /// their next commands already), so a spinning wait blocks at once and leaves the
    /// cores to the solvers. A busy-polling policy stays busy.
    pub fn recv_status_with(
        &self,
        role: Role,
        check: &mut dyn FnMut() -> Result<(), LinkError>,
        patient: bool,
    ) -> Result<Status, LinkError> {
        let i = solver_index(role);
        let sub = &self.status[i];
        let mut policy = self.policy;
        if patient && matches!(policy.mode, WaitMode::SpinThenBlock(_)) {
            policy.mode = WaitMode::Block;
        }
        wait_for(
            &self.wake,
            &policy,
            &mut || {
                sub.receive()
                    .map(|s| s.map(|s| *s.payload()))
                    .map_err(|e| LinkError::iox("receiving a status", e))
            },
            check,
        )
        .map_err(|e| match e {
            LinkError::Timeout { seconds, .. } => LinkError::Timeout {
                what: format!(
                    "the {role} solver to answer (it is alive but silent: hung, or a step slower than coupling.step_timeout_s)"
                ),
                seconds,
            },
            other => other,
        })
    }
}

/// Commands a solver holds while it waits for data: the Advances the coupler sends ahead
/// ([`AHEAD`]) and a Stop, with room to spare.
const PENDING_COMMANDS: usize = CONTROL_QUEUE;

/// Moves the commands that have arrived into `pending`, in order, up to its cap; true if a
/// Stop came, which drops the commands before it (the partner failed: the Advances in hand
/// stay unanswered) and ends the taking.
fn take_commands<S: Service>(
    control: &Subscriber<S, Command, ()>,
    pending: &mut VecDeque<Command>,
) -> Result<bool, LinkError> {
    while pending.len() < PENDING_COMMANDS
        && let Some(c) = receive_command(control)?
    {
        if c.kind == CommandKind::Stop as u32 {
            pending.clear();
            pending.push_back(c);
            return Ok(true);
        }
        pending.push_back(c);
    }
    Ok(false)
}

/// The next command, if one has arrived.
fn receive_command<S: Service>(
    control: &Subscriber<S, Command, ()>,
) -> Result<Option<Command>, LinkError> {
    control
        .receive()
        .map(|s| s.map(|s| *s.payload()))
        .map_err(|e| LinkError::iox("receiving a command", e))
}

/// Ok while the coupler of `node`'s run is alive; `PeerDied` once it is gone.
fn coupler_alive<S: Service>(node: &Node<S>) -> Result<(), LinkError> {
    if node_alive(node, Role::Coupler)? {
        Ok(())
    } else {
        Err(LinkError::PeerDied {
            role: "coupler".into(),
            detail: "it is no longer running".into(),
        })
    }
}

/// The endpoints of a solver: commands in, status out, its data output
/// (`Out`) and its partner's data (`In`).
pub struct SolverLink<
    S: Service,
    In: Debug + ZeroCopySend + 'static,
    Out: Debug + ZeroCopySend + 'static,
> {
    node: Node<S>,
    role: Role,
    run: RunId,
    control: Subscriber<S, Command, ()>,
    status: Publisher<S, Status, ()>,
    input: Subscriber<S, [In], MessageHeader>,
    output_service: PubSubFactory<S, [Out], MessageHeader>,
    output: Option<Publisher<S, [Out], MessageHeader>>,
    wake_coupler: Notifier<S>,
    wake_partner: Notifier<S>,
    wake: Listener<S>,
    latest: Option<Sample<S, [In], MessageHeader>>,
    /// The partner's next sample after `latest`, received ahead of the command that uses
    /// it ([`EarlyInput`]), and whether it was handed out.
    early: Option<Sample<S, [In], MessageHeader>>,
    early_delivered: bool,
    /// Commands received while waiting for data or answering a step (the coupler sends
    /// the Advances ahead, [`AHEAD`]), in order, served before the queue.
    pending: VecDeque<Command>,
    policy: WaitPolicy,
}

/// The partner's data of a step after the one in use, taken as soon as it arrives: the
/// parallel coupling scheme publishes the particles' kinematics of step k while the fluid
/// still computes step k, and a solver may start the work that needs them alone
/// ([`crate::serve::SolverSide::early_input`]). Obtained from
/// [`SolverLink::input_and_early`]; the sample stays queued for the next
/// [`SolverLink::input`].
pub struct EarlyInput<'a, S: Service, In: Debug + ZeroCopySend + 'static> {
    input: &'a Subscriber<S, [In], MessageHeader>,
    early: &'a mut Option<Sample<S, [In], MessageHeader>>,
    delivered: &'a mut bool,
    /// Step of the data in use (`None` before the first).
    after: Option<u64>,
}

/// What [`SolverLink::input_and_early`] returns: the header and records of the data in
/// use, and the poll of the next.
pub type InputAndEarly<'a, S, In> = (MessageHeader, &'a [In], EarlyInput<'a, S, In>);

impl<S: Service, In: Debug + ZeroCopySend + Copy + 'static> EarlyInput<'_, S, In> {
    /// Hands the partner's data of a step after the one in use to `f`, once, if it has
    /// arrived; never waits.
    pub fn poll(&mut self, f: &mut dyn FnMut(&MessageHeader, &[In])) -> Result<(), LinkError> {
        if receive_next(self.input, self.early, self.after)? {
            *self.delivered = false;
        }
        if let Some(s) = self.early.as_ref()
            && !*self.delivered
        {
            *self.delivered = true;
            let header = *s.user_header();
            // A malformed sample is reported by the `input` that uses it.
            if header.count as usize == s.payload().len() {
                f(&header, s.payload());
            }
        }
        Ok(())
    }
}

/// Receives the partner's next sample after step `after` into `early`, if `early` is empty
/// and one has arrived; true if it took one. Older samples (a resumed partner publishing
/// its checkpoint's step again) are what the data in use already covers, and are dropped.
fn receive_next<S: Service, In: Debug + ZeroCopySend + 'static>(
    input: &Subscriber<S, [In], MessageHeader>,
    early: &mut Option<Sample<S, [In], MessageHeader>>,
    after: Option<u64>,
) -> Result<bool, LinkError> {
    if early.is_some() {
        return Ok(false);
    }
    while let Some(s) = input
        .receive()
        .map_err(|e| LinkError::iox("receiving data", e))?
    {
        if after.is_none_or(|a| s.user_header().step > a) {
            *early = Some(s);
            return Ok(true);
        }
    }
    Ok(false)
}

/// Whether `latest` is the partner's data of step `step` or newer.
fn covers<S: Service, In: Debug + ZeroCopySend + 'static>(
    latest: &Option<Sample<S, [In], MessageHeader>>,
    step: u64,
) -> bool {
    latest
        .as_ref()
        .is_some_and(|s| s.user_header().step >= step)
}

/// The particle solver's link: loads in, kinematics out.
pub type DemLink<S> = SolverLink<S, ParticleLoad, ParticleKinematics>;
/// The fluid solver's link: kinematics in, loads out.
pub type FluidLink<S> = SolverLink<S, ParticleKinematics, ParticleLoad>;

impl<S: Service, In, Out> SolverLink<S, In, Out>
where
    In: Debug + ZeroCopySend + Copy + 'static,
    Out: Debug + ZeroCopySend + Copy + 'static,
{
    /// Joins run `run` as `role` (Dem or Fluid); waits up to `timeout` for the
    /// coupler of that run to exist.
    pub fn connect(
        run: &RunId,
        role: Role,
        policy: WaitPolicy,
        timeout: Duration,
    ) -> Result<Self, LinkError> {
        let (in_name, out_name, partner) = match role {
            Role::Dem => ("loads", "kinematics", Role::Fluid),
            Role::Fluid => ("kinematics", "loads", Role::Dem),
            Role::Coupler => {
                return Err(LinkError::Usage(
                    "the coupler does not connect as a solver".into(),
                ));
            }
        };
        let node = create_node::<S>(run, role)?;
        let start = Instant::now();
        let last_service = run.service_name(&format!("control/{}", role.name()))?;
        let ready = |node: &Node<S>| -> Result<bool, LinkError> {
            Ok(node_alive(node, Role::Coupler)?
                && S::does_exist(
                    &last_service,
                    node.config(),
                    MessagingPattern::PublishSubscribe,
                )
                .map_err(|e| LinkError::iox("looking up the control service", e))?)
        };
        while !ready(&node)? {
            if start.elapsed() > timeout {
                // Nobody else may ever come for this run id (a typo, a
                // coupler that already ended): leave nothing behind.
                drop(node);
                remove_if_abandoned::<S>(run);
                return Err(LinkError::Timeout {
                    what: format!(
                        "a coupler with run id {run} (start `slurry run` first; it prints the run id)"
                    ),
                    seconds: timeout.as_secs_f64(),
                });
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let wake = listener(&node, run, role)?;
        let wake_coupler = notifier(&node, run, Role::Coupler)?;
        let wake_partner = notifier(&node, run, partner)?;
        let status = open_pubsub::<S, Status>(
            &node,
            &run.service_name(&format!("status/{}", role.name()))?,
            PROTOCOL_VERSION,
            1,
            2,
        )?
        .publisher_builder()
        .create()
        .map_err(|e| LinkError::iox("creating the status publisher", e))?;
        let input = open_slices::<S, In>(&node, &run.service_name(in_name)?, PROTOCOL_VERSION, 3)?
            .subscriber_builder()
            .create()
            .map_err(|e| LinkError::iox("creating the data subscriber", e))?;
        let output_service =
            open_slices::<S, Out>(&node, &run.service_name(out_name)?, PROTOCOL_VERSION, 3)?;
        // The control subscriber comes last: the coupler takes its existence
        // as "attached", so every other port must be up by then.
        let control = open_pubsub::<S, Command>(
            &node,
            &run.service_name(&format!("control/{}", role.name()))?,
            PROTOCOL_VERSION,
            1,
            2,
        )?
        .subscriber_builder()
        .create()
        .map_err(|e| LinkError::iox("creating the control subscriber", e))?;
        Ok(Self {
            node,
            role,
            run: run.clone(),
            control,
            status,
            input,
            output_service,
            output: None,
            wake_coupler,
            wake_partner,
            wake,
            latest: None,
            early: None,
            early_delivered: false,
            pending: VecDeque::with_capacity(PENDING_COMMANDS),
            policy,
        })
    }

    /// This solver's role.
    pub fn role(&self) -> Role {
        self.role
    }

    /// The run this link belongs to.
    pub fn run(&self) -> &RunId {
        &self.run
    }

    fn coupler_alive(&self) -> Result<(), LinkError> {
        coupler_alive(&self.node)
    }

    /// Waits for the next command from the coupler (exits with an error if the
    /// coupler dies).
    pub fn next_command(&mut self) -> Result<Command, LinkError> {
        if let Some(c) = self.pending.pop_front() {
            return Ok(c);
        }
        wait_for(
            &self.wake,
            &self.policy,
            &mut || receive_command(&self.control),
            &mut || self.coupler_alive(),
        )
    }

    /// [`Self::next_command`], handing the partner's data of the next step to `f` if it
    /// arrives while this waits ([`EarlyInput`]).
    pub fn next_command_early(
        &mut self,
        f: &mut dyn FnMut(&MessageHeader, &[In]),
    ) -> Result<Command, LinkError> {
        if let Some(c) = self.pending.pop_front() {
            return Ok(c);
        }
        let mut early = EarlyInput {
            input: &self.input,
            early: &mut self.early,
            delivered: &mut self.early_delivered,
            after: self.latest.as_ref().map(|s| s.user_header().step),
        };
        let (control, node) = (&self.control, &self.node);
        wait_for(
            &self.wake,
            &self.policy,
            &mut || {
                // The data first: it comes before the command that uses it, and the work
                // it allows should start before that command is served.
                early.poll(f)?;
                receive_command(control)
            },
            &mut || coupler_alive(node),
        )
    }

    /// Sends a status to the coupler, and wakes it unless it is a step done while this
    /// solver holds at least [`LOW_WATER`] Advances (the coupler reads it with the next one
    /// that wakes it). Takes the commands that have arrived into the pending queue first,
    /// to count them; a Stop among them drops the commands before it, as
    /// [`Self::wait_input_or_stop`] does.
    pub fn send_status(&mut self, status: Status) -> Result<(), LinkError> {
        take_commands(&self.control, &mut self.pending)?;
        let ahead = self
            .pending
            .iter()
            .filter(|c| c.kind == CommandKind::Advance as u32)
            .count();
        let quiet = status.kind == StatusKind::StepDone as u32 && ahead >= LOW_WATER;
        send_value(&self.status, (!quiet).then_some(&self.wake_coupler), status)
    }

    /// Sets up the output publisher for `count` records per message
    /// (the maximum slice length comes from the scene).
    pub fn prepare_output(&mut self, count: usize) -> Result<(), LinkError> {
        let publisher = self
            .output_service
            .publisher_builder()
            .initial_max_slice_len(count.max(1))
            .allocation_strategy(AllocationStrategy::Static)
            .max_loaned_samples(1)
            .create()
            .map_err(|e| LinkError::iox("creating the data publisher", e))?;
        self.output = Some(publisher);
        Ok(())
    }

    /// Publishes `count` records written in place by `fill` (zero-copy), for
    /// the state after macro step `step` at `time`, and wakes the partner.
    pub fn publish(
        &self,
        step: u64,
        time: f64,
        count: usize,
        fill: impl FnMut(usize) -> Out,
    ) -> Result<(), LinkError> {
        let publisher = self
            .output
            .as_ref()
            .ok_or_else(|| LinkError::Protocol("publish before prepare_output".into()))?;
        let mut sample = publisher
            .loan_slice_uninit(count)
            .map_err(|e| LinkError::iox("loaning a data sample", e))?;
        *sample.user_header_mut() = MessageHeader {
            run_id: self.run.value(),
            step,
            time,
            count: count as u64,
        };
        let sample = sample.write_from_fn(fill);
        sample
            .send()
            .map_err(|e| LinkError::iox("sending a data sample", e))?;
        notify_ignore(&self.wake_partner);
        Ok(())
    }

    /// Receives whatever the partner has published, without waiting (the
    /// `Connect` step of the handshake: first contact with its publisher
    /// while it is idle). Returns the step of the newest data, if any.
    pub fn connect_input(&mut self) -> Result<Option<u64>, LinkError> {
        if let Some(s) = self.early.take() {
            self.latest = Some(s);
        }
        while let Some(s) = self
            .input
            .receive()
            .map_err(|e| LinkError::iox("receiving data", e))?
        {
            self.latest = Some(s);
        }
        Ok(self.latest.as_ref().map(|s| s.user_header().step))
    }

    /// Waits for the partner's data of step `step` (or newer) and returns its
    /// header and records, borrowed from shared memory until the next call.
    pub fn input(&mut self, step: u64) -> Result<(MessageHeader, &[In]), LinkError> {
        let (header, input, _) = self.input_and_early(step)?;
        Ok((header, input))
    }

    /// Waits until the partner's data of step `step` (or newer) has arrived, or a Stop:
    /// true for the data ([`Self::input`] then returns it at once), false for a Stop,
    /// which [`Self::next_command`] then returns, the commands before it dropped. A
    /// partner that failed publishes nothing more, and the coupler, which sends each
    /// Advance ahead, stops the run with its Advance unanswered. Other commands that
    /// arrive meanwhile are kept, in order, for [`Self::next_command`].
    pub fn wait_input_or_stop(&mut self, step: u64) -> Result<bool, LinkError> {
        if covers(&self.latest, step) || self.early.is_some() {
            return Ok(true);
        }
        let (input, control, pending, node) =
            (&self.input, &self.control, &mut self.pending, &self.node);
        let (early, delivered) = (&mut self.early, &mut self.early_delivered);
        let latest = self.latest.as_ref().map(|s| s.user_header().step);
        wait_for(
            &self.wake,
            &self.policy,
            &mut || {
                // The next sample in order (kept as the early one, which `input` takes);
                // the data of this command, not of the next: no early hand-out.
                if receive_next(input, early, latest)? {
                    *delivered = true;
                    return Ok(Some(true));
                }
                Ok(take_commands(control, pending)?.then_some(false))
            },
            &mut || coupler_alive(node),
        )
    }

    /// [`Self::input`], and the partner's data of a later step as it arrives
    /// ([`EarlyInput`]), to poll while the step runs.
    pub fn input_and_early(&mut self, step: u64) -> Result<InputAndEarly<'_, S, In>, LinkError> {
        let have = |latest: &Option<Sample<S, [In], MessageHeader>>| covers(latest, step);
        if !have(&self.latest)
            && let Some(s) = self.early.take()
        {
            // The next sample in order, received ahead.
            self.latest = Some(s);
        }
        if !have(&self.latest) {
            let input = &self.input;
            let latest = &mut self.latest;
            let node = &self.node;
            wait_for(
                &self.wake,
                &self.policy,
                &mut || {
                    // Take samples in order only up to the one asked for: a newer one
                    // (a partner that ran ahead) stays queued for the next call instead
                    // of replacing the one this step needs.
                    while !have(latest) {
                        match input
                            .receive()
                            .map_err(|e| LinkError::iox("receiving data", e))?
                        {
                            Some(s) => *latest = Some(s),
                            None => break,
                        }
                    }
                    Ok(have(latest).then_some(()))
                },
                &mut || coupler_alive(node),
            )?;
        }
        let sample = self.latest.as_ref().expect("checked above");
        let header = *sample.user_header();
        if header.count as usize != sample.payload().len() {
            return Err(LinkError::Protocol(format!(
                "data header says {} records, the slice holds {}",
                header.count,
                sample.payload().len()
            )));
        }
        let early = EarlyInput {
            input: &self.input,
            early: &mut self.early,
            delivered: &mut self.early_delivered,
            after: Some(header.step),
        };
        Ok((header, sample.payload(), early))
    }
}

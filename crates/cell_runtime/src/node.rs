//! A started ROS 2 node: name, namespace and parameters from the command line, DDS set up from
//! the ROS environment, the spinner running, and typed helpers to make topics and services.

use crate::args::{normalize_namespace, parse_ros_args, resolve_name};
use crate::dds_env::DdsEnvironment;
use crate::logger::Logger;
use crate::params::{params_from_file, ParamValue};
use crate::security::Security;
use anyhow::{anyhow, Context as _};
use packing_msgs::topics::{Action, Service, Topic};
use packing_msgs::{RosAction, RosMessage, RosService};
use ros2_client::action::{
    ActionClient, ActionClientQosPolicies, ActionServerQosPolicies, AsyncActionServer,
};
use ros2_client::{
    Client, Context, Name, Node, NodeName, NodeOptions, Publisher, QosProfile, Server,
    ServiceMapping, Subscription,
};

/// A service's request and reply QoS: each announces its own type's hash, as rmw does.
fn service_qos<S: RosService>() -> (QosProfile, QosProfile) {
    let qos = crate::qos::service();
    (
        qos.clone().type_hash(S::REQUEST_HASH),
        qos.type_hash(S::RESPONSE_HASH),
    )
}

/// An action's QoS: its services and feedback reliable and volatile, its status latched (a late
/// client hears how its goal stands).
fn action_qos() -> (QosProfile, QosProfile) {
    (crate::qos::reliable(100), crate::qos::latched(1))
}

type Validator = dyn Fn(&str, &ParamValue) -> Result<(), String> + Send + Sync;

/// The parameter every ROS 2 node has besides its own: follow `/clock` instead of the system
/// clock. ros2-client keeps it and checks it is a boolean when it is set at run time.
pub const USE_SIM_TIME: &str = "use_sim_time";

pub struct CellNode {
    pub node: Node,
    pub namespace: String,
    pub name: String,
    /// Command-line arguments that were not ROS arguments.
    pub args: Vec<String>,
    pub logger: Logger,
    // Dropped last, after the node: lets DDS say goodbye to its peers.
    _context: Context,
}

impl CellNode {
    /// Starts a node named `default_name` (unless `__node:=` says otherwise) that declares
    /// `defaults` as its parameters, overridden by params files and `-p`.
    pub fn start(default_name: &str, defaults: &[(&str, ParamValue)]) -> anyhow::Result<CellNode> {
        Self::start_with_args(default_name, defaults, std::env::args().skip(1))
    }

    /// Like [`CellNode::start`], with a check that every parameter value, also one set at run
    /// time through the parameter services, must pass.
    pub fn start_validated(
        default_name: &str,
        defaults: &[(&str, ParamValue)],
        validator: impl Fn(&str, &ParamValue) -> Result<(), String> + Send + Sync + 'static,
    ) -> anyhow::Result<CellNode> {
        Self::start_full(
            default_name,
            defaults,
            std::env::args().skip(1),
            Some(Box::new(validator)),
        )
    }

    pub fn start_with_args(
        default_name: &str,
        defaults: &[(&str, ParamValue)],
        args: impl IntoIterator<Item = String>,
    ) -> anyhow::Result<CellNode> {
        Self::start_full(default_name, defaults, args, None)
    }

    fn start_full(
        default_name: &str,
        defaults: &[(&str, ParamValue)],
        args: impl IntoIterator<Item = String>,
        validator: Option<Box<Validator>>,
    ) -> anyhow::Result<CellNode> {
        let ros_args = parse_ros_args(args).map_err(|e| anyhow!(e))?;
        let name = ros_args
            .node_name
            .clone()
            .unwrap_or_else(|| default_name.to_string());
        let namespace = match std::env::var("ROS_NAMESPACE") {
            Ok(ns) if ros_args.namespace.is_none() => {
                normalize_namespace(&ns).map_err(|e| anyhow!(e))?
            }
            _ => ros_args.namespace.clone().unwrap_or_else(|| "/".into()),
        };
        let full_name = resolve_name(&namespace, &name);

        let mut values: Vec<(String, ParamValue)> = defaults
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect();
        for file in &ros_args.params_files {
            let text = std::fs::read_to_string(file)
                .with_context(|| format!("cannot read params file {file}"))?;
            values
                .extend(params_from_file(&text, file, &name, &full_name).map_err(|e| anyhow!(e))?);
        }
        values.extend(ros_args.params.iter().cloned());
        let mut options = NodeOptions::new()
            .enable_rosout(true)
            .start_parameter_services(true);
        for (key, default) in defaults {
            // The last value given wins; `values` starts with the defaults, so one is there.
            let value = values
                .iter()
                .rev()
                .find(|(k, _)| k == key)
                .map_or_else(|| default.clone(), |(_, v)| v.clone());
            options = options.declare_parameter(key, value);
        }
        if let Some((_, value)) = values.iter().rev().find(|(k, _)| k == USE_SIM_TIME) {
            if !matches!(value, ParamValue::Boolean(_)) {
                return Err(anyhow!(
                    "parameter `{USE_SIM_TIME}`: must be true or false, not {value:?}"
                ));
            }
            options = options.declare_parameter(USE_SIM_TIME, value.clone());
        }
        if let Some((unknown, _)) = values
            .iter()
            .find(|(k, _)| k != USE_SIM_TIME && !defaults.iter().any(|(d, _)| d == k))
        {
            let known: Vec<&str> = defaults.iter().map(|(k, _)| *k).collect();
            return Err(anyhow!(
                "{name} has no parameter `{unknown}` (it has: {})",
                known.join(", ")
            ));
        }
        if let Some(validator) = validator {
            for (key, value) in values.iter().filter(|(k, _)| k != USE_SIM_TIME) {
                validator(key, value).map_err(|e| anyhow!("parameter `{key}`: {e}"))?;
            }
            options = options.parameter_validator(validator);
        }

        let environment = DdsEnvironment::from_env().map_err(|e| anyhow!(e))?;
        let security =
            Security::from_vars(|key| std::env::var(key).ok(), ros_args.enclave.as_deref())
                .map_err(|e| anyhow!("{full_name}: {e}"))?;
        crate::dds_log::install(&name, matches!(security, Security::Enclave { .. }));
        let context = Context::from_domain_participant(environment.participant(&security)?)
            .map_err(|e| anyhow!("cannot start DDS: {e:?}"))?;
        let node_name =
            NodeName::new(&namespace, &name).map_err(|e| anyhow!("bad node name {name}: {e:?}"))?;
        let mut node = context
            .new_node(node_name, options)
            .map_err(|e| anyhow!("cannot create node {full_name}: {e:?}"))?;
        let spinner = node
            .spinner()
            .map_err(|e| anyhow!("cannot start spinner: {e:?}"))?;
        // The spinner makes its own two subscriptions in its first poll, before its loop's
        // first await; the node makes its endpoints only after that. With DDS security on,
        // RustDDS 0.15 can deadlock when two threads make endpoints at once: one holds the
        // participant's lock and waits for the security plugins', the other the reverse (seen
        // as a secure test hanging in `create_topic` while the spinner was in
        // `create_subscription`).
        let (started, on_start) = std::sync::mpsc::channel();
        std::thread::Builder::new()
            .name("spinner".into())
            .spawn(move || {
                smol::block_on(async move {
                    let mut spin = Box::pin(spinner.spin());
                    let first = futures::poll!(spin.as_mut());
                    let _ = started.send(());
                    if first.is_pending() {
                        let _ = spin.await;
                    }
                })
            })?;
        let _ = on_start.recv();
        let logger = Logger::new(&name, node.logging_handle());
        match &security {
            Security::Off => {}
            Security::Enclave { enclave, .. } => logger.info(&format!("secure: enclave {enclave}")),
            Security::PermissiveWithout(warning) => logger.warn(warning),
        }
        Ok(CellNode {
            node,
            namespace,
            name,
            args: ros_args.rest,
            logger,
            _context: context,
        })
    }

    fn topic_name(&self, name: &str) -> anyhow::Result<Name> {
        let full = resolve_name(&self.namespace, name);
        Name::parse(&full).map_err(|e| anyhow!("bad topic or service name {full}: {e:?}"))
    }

    /// The DDS topic `name` (resolved in the node's namespace) of message type `T`.
    fn dds_topic<T: RosMessage>(
        &mut self,
        name: &str,
        qos: &QosProfile,
    ) -> anyhow::Result<(Name, ros2_client::dds::rustdds::Topic)> {
        let name = self.topic_name(name)?;
        let topic = self
            .node
            .create_topic(&name, T::type_name(), qos)
            .map_err(|e| anyhow!("cannot create topic {name}: {e:?}"))?;
        Ok((name, topic))
    }

    pub fn publisher<T: RosMessage>(
        &mut self,
        topic: &str,
        qos: &QosProfile,
    ) -> anyhow::Result<Publisher<T>> {
        let (name, topic) = self.dds_topic::<T>(topic, qos)?;
        self.node
            .create_publisher(&topic, Some(qos.clone().type_hash(T::TYPE_HASH)))
            .map_err(|e| anyhow!("cannot publish {name}: {e:?}"))
    }

    pub fn subscription<T: RosMessage>(
        &mut self,
        topic: &str,
        qos: &QosProfile,
    ) -> anyhow::Result<Subscription<T>> {
        let (name, topic) = self.dds_topic::<T>(topic, qos)?;
        self.node
            .create_subscription(&topic, Some(qos.clone().type_hash(T::TYPE_HASH)))
            .map_err(|e| anyhow!("cannot subscribe {name}: {e:?}"))
    }

    pub fn server<S: RosService>(
        &mut self,
        service: &str,
        mapping: ServiceMapping,
    ) -> anyhow::Result<Server<S::Request, S::Response>> {
        let name = self.topic_name(service)?;
        let (request, reply) = service_qos::<S>();
        self.node
            .create_server(mapping, &name, &S::type_name(), request, reply)
            .map_err(|e| anyhow!("cannot serve {name}: {e:?}"))
    }

    pub fn client<S: RosService>(
        &mut self,
        service: &str,
        mapping: ServiceMapping,
    ) -> anyhow::Result<Client<S::Request, S::Response>> {
        let name = self.topic_name(service)?;
        let (request, reply) = service_qos::<S>();
        self.node
            .create_client(mapping, &name, &S::type_name(), request, reply)
            .map_err(|e| anyhow!("cannot call {name}: {e:?}"))
    }

    /// A publisher on a topic of the graph contract (`packing_msgs::topics`).
    pub fn advertise<T: RosMessage>(&mut self, topic: Topic<T>) -> anyhow::Result<Publisher<T>> {
        self.publisher(topic.name, &topic.qos.profile())
    }

    /// A subscription to a topic of the graph contract.
    pub fn subscribe<T: RosMessage>(&mut self, topic: Topic<T>) -> anyhow::Result<Subscription<T>> {
        self.subscription(topic.name, &topic.qos.profile())
    }

    /// A server for a service of the graph contract.
    pub fn serve<S: RosService>(
        &mut self,
        service: Service<S>,
        mapping: ServiceMapping,
    ) -> anyhow::Result<Server<S::Request, S::Response>> {
        self.server::<S>(service.name, mapping)
    }

    /// The server of an action of the graph contract (QoS: `action_qos`).
    pub fn action_server<A: RosAction>(
        &mut self,
        action: Action<A>,
        mapping: ServiceMapping,
    ) -> anyhow::Result<AsyncActionServer<A::Goal, A::Result, A::Feedback>> {
        let name = self.topic_name(action.name)?;
        let (volatile, status) = action_qos();
        let qos = ActionServerQosPolicies {
            goal_service: volatile.clone(),
            result_service: volatile.clone(),
            cancel_service: volatile.clone(),
            feedback_publisher: volatile,
            status_publisher: status,
            type_hashes: Some(A::TYPE_HASHES),
        };
        let server = self
            .node
            .create_action_server(mapping, &name, &A::type_name(), qos)
            .map_err(|e| anyhow!("cannot serve the action {name}: {e:?}"))?;
        Ok(AsyncActionServer::new(server))
    }

    /// A client of an action of the graph contract, with the server's QoS.
    pub fn action_client<A: RosAction>(
        &mut self,
        action: Action<A>,
        mapping: ServiceMapping,
    ) -> anyhow::Result<ActionClient<A::Goal, A::Result, A::Feedback>> {
        let name = self.topic_name(action.name)?;
        let (volatile, status) = action_qos();
        let qos = ActionClientQosPolicies {
            goal_service: volatile.clone(),
            result_service: volatile.clone(),
            cancel_service: volatile.clone(),
            feedback_subscription: volatile,
            status_subscription: status,
            type_hashes: Some(A::TYPE_HASHES),
        };
        self.node
            .create_action_client(mapping, &name, &A::type_name(), qos)
            .map_err(|e| anyhow!("cannot call the action {name}: {e:?}"))
    }

    /// A client of a service of the graph contract.
    pub fn client_of<S: RosService>(
        &mut self,
        service: Service<S>,
        mapping: ServiceMapping,
    ) -> anyhow::Result<Client<S::Request, S::Response>> {
        self.client::<S>(service.name, mapping)
    }

    /// The current value of a declared parameter (it may have been set at run time).
    pub fn param(&self, name: &str) -> ParamValue {
        self.node.get_parameter(name).unwrap_or(ParamValue::NotSet)
    }

    pub fn param_str(&self, name: &str) -> String {
        match self.param(name) {
            ParamValue::String(s) => s,
            ParamValue::Integer(i) => i.to_string(),
            ParamValue::Double(d) => d.to_string(),
            ParamValue::Boolean(b) => b.to_string(),
            _ => String::new(),
        }
    }

    pub fn param_f64(&self, name: &str) -> Option<f64> {
        match self.param(name) {
            ParamValue::Double(d) => Some(d),
            ParamValue::Integer(i) => Some(i as f64),
            _ => None,
        }
    }

    pub fn param_i64(&self, name: &str) -> Option<i64> {
        match self.param(name) {
            ParamValue::Integer(i) => Some(i),
            _ => None,
        }
    }

    pub fn param_bool(&self, name: &str) -> Option<bool> {
        match self.param(name) {
            ParamValue::Boolean(b) => Some(b),
            _ => None,
        }
    }
}

/// `enhanced` (Fast DDS style, the default) or `cyclone` (rmw_cyclonedds style).
pub fn service_mapping(name: &str) -> anyhow::Result<ServiceMapping> {
    match name {
        "enhanced" | "" => Ok(ServiceMapping::Enhanced),
        "cyclone" => Ok(ServiceMapping::Cyclone),
        other => Err(anyhow!(
            "service mapping `{other}` is not one of: enhanced, cyclone"
        )),
    }
}

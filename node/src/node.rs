//! The zenoh side of `serve`, after rmw_zenoh's conventions: one session,
//! a node's liveliness token and one for each publisher and subscription,
//! data on `<domain>/<topic>/<DDS type>/<RIHS01 hash>`, every sample with
//! its attachment (sequence number, source timestamp, publisher GID).

use crate::inbox::{Checker, Topic};
use crate::session::text_of;
use crate::NodeError;
use armctl::motion::targets::{unix_now_ns, Mailbox};
use armctl_ros2::msg::{JointState, Message, StringMsg};
use armctl_ros2::names::{self, Attachment, EntityKind, NodeName, QOS_KEEP_LAST_10};
use armctl_ros2::type_hash::rihs01;
use std::sync::Arc;
use std::time::SystemTime;
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::{Session, Wait};

/// Where and as what the node appears.
#[derive(Debug, Clone)]
pub struct Identity {
    /// The ROS domain.
    pub domain: u32,
    /// The namespace, as [`names::namespace`] gives it.
    pub namespace: String,
    /// The node's name.
    pub name: String,
}

/// A publisher with what rmw_zenoh sends along.
struct Outlet {
    publisher: Publisher<'static>,
    gid: [u8; 16],
    sequence: i64,
}

impl Outlet {
    fn put(&mut self, payload: Vec<u8>) -> zenoh::Result<()> {
        self.sequence += 1;
        let attachment = Attachment {
            sequence: self.sequence,
            source_timestamp_ns: unix_now_ns(),
            gid: self.gid,
        };
        self.publisher
            .put(payload)
            .attachment(attachment.to_bytes().to_vec())
            .wait()
    }
}

/// The open node: dropping it undeclares everything and leaves the network.
pub struct Node {
    session: Session,
    joint_states: Outlet,
    status: Outlet,
    _subscriptions: Vec<Subscriber<()>>,
    _tokens: Vec<LivelinessToken>,
}

/// A GID for entity `entity` of the session: its id's bytes, mixed with the
/// entity number, so that each publisher has its own.
fn gid(session: &Session, entity: u32) -> [u8; 16] {
    let mut g = session.zid().to_le_bytes();
    for (i, b) in entity.to_le_bytes().iter().enumerate() {
        g[12 + i] ^= b;
    }
    g
}

impl Node {
    /// Opens the session and declares the node, its two publishers
    /// (`joint_states`, `armctl/status`) and its three subscriptions, whose
    /// samples are checked by `checker` and filed in `mailbox` (which wakes
    /// the control loop), a refusal said on stderr.
    pub fn open(
        config: zenoh::Config,
        id: &Identity,
        checker: Checker,
        mailbox: Arc<Mailbox>,
    ) -> Result<Node, NodeError> {
        let session = zenoh::open(config)
            .wait()
            .map_err(|e| NodeError::Zenoh(format!("cannot open a session: {}", text_of(&e))))?;
        let zid = session.zid().to_string();
        let node = NodeName {
            domain: id.domain,
            session_id: &zid,
            node_id: 0,
            namespace: &id.namespace,
            name: &id.name,
        };
        let mut tokens = vec![declare_token(&session, node.token())?];
        let mut entity = 10;
        let mut outlet = |topic: &str, ros_type: &str| -> Result<Outlet, NodeError> {
            let fq = names::fully_qualified(&id.namespace, topic)?;
            let hash = rihs01(ros_type)?;
            let key = names::topic_key(id.domain, &fq, ros_type, &hash);
            // A slow or stalled subscriber must never hold up the control
            // loop: samples it cannot take are dropped, not waited for.
            let publisher = session
                .declare_publisher(key.clone())
                .congestion_control(CongestionControl::Drop)
                .wait()
                .map_err(|e| {
                    NodeError::Zenoh(format!("cannot publish on {key}: {}", text_of(&e)))
                })?;
            tokens.push(declare_token(
                &session,
                node.entity_token(
                    entity,
                    EntityKind::Publisher,
                    &fq,
                    ros_type,
                    &hash,
                    QOS_KEEP_LAST_10,
                ),
            )?);
            let g = gid(&session, entity);
            entity += 1;
            Ok(Outlet {
                publisher,
                gid: g,
                sequence: 0,
            })
        };
        let joint_states = outlet("joint_states", JointState::TYPE)?;
        let status = outlet("armctl/status", StringMsg::TYPE)?;
        let mut subscriptions = Vec::new();
        for topic in [Topic::Point, Topic::Pose, Topic::Joints] {
            let filing = (&checker, &mailbox);
            subscriptions.push(subscribe(
                &session,
                id,
                &node,
                topic,
                entity,
                filing,
                &mut tokens,
            )?);
            entity += 1;
        }
        Ok(Node {
            session,
            joint_states,
            status,
            _subscriptions: subscriptions,
            _tokens: tokens,
        })
    }

    /// Publishes a joint state.
    pub fn publish_joint_state(&mut self, js: &JointState) -> Result<(), NodeError> {
        self.joint_states
            .put(js.to_cdr())
            .map_err(|e| NodeError::Zenoh(format!("cannot publish joint_states: {}", text_of(&e))))
    }

    /// Publishes the status text.
    pub fn publish_status(&mut self, text: String) -> Result<(), NodeError> {
        self.status
            .put(StringMsg { data: text }.to_cdr())
            .map_err(|e| NodeError::Zenoh(format!("cannot publish armctl/status: {}", text_of(&e))))
    }

    /// How many zenoh peers and routers the session is connected to.
    pub fn connections(&self) -> usize {
        let info = self.session.info();
        info.peers_zid().wait().count() + info.routers_zid().wait().count()
    }

    /// The session's id, as the tokens carry it.
    pub fn session_id(&self) -> String {
        self.session.zid().to_string()
    }

    /// Undeclares everything and closes the session.
    pub fn close(self) -> Result<(), NodeError> {
        let Node {
            session,
            joint_states,
            status,
            _subscriptions,
            _tokens,
        } = self;
        drop(_tokens);
        drop(_subscriptions);
        drop(joint_states);
        drop(status);
        session
            .close()
            .wait()
            .map_err(|e| NodeError::Zenoh(format!("closing the session: {}", text_of(&e))))
    }
}

/// Subscribes to `topic`, entity `entity` of `node`: each sample checked
/// and filed in the mailbox (`filing`), a refusal said on stderr; its
/// liveliness token joins `tokens`.
fn subscribe(
    session: &Session,
    id: &Identity,
    node: &NodeName<'_>,
    topic: Topic,
    entity: u32,
    (checker, mailbox): (&Checker, &Arc<Mailbox>),
    tokens: &mut Vec<LivelinessToken>,
) -> Result<Subscriber<()>, NodeError> {
    let fq = names::fully_qualified(&id.namespace, topic.name())?;
    let hash = rihs01(topic.ros_type())?;
    let key = names::topic_key(id.domain, &fq, topic.ros_type(), &hash);
    let (checker, mailbox) = (checker.clone(), Arc::clone(mailbox));
    let sub = session
        .declare_subscriber(key.clone())
        .callback(move |sample| {
            let payload = sample.payload().to_bytes();
            let outcome = checker.check(topic, &payload, SystemTime::now());
            // When the sender published it, if its attachment says.
            let sent_ns = sample
                .attachment()
                .and_then(|a| Attachment::from_bytes(&a.to_bytes()).ok())
                .map(|a| a.source_timestamp_ns);
            if let Some(text) = mailbox.file(topic.name(), outcome, sent_ns) {
                eprintln!("armctl serve: rejected {text}");
            }
        })
        .wait()
        .map_err(|e| NodeError::Zenoh(format!("cannot subscribe to {key}: {}", text_of(&e))))?;
    tokens.push(declare_token(
        session,
        node.entity_token(
            entity,
            EntityKind::Subscription,
            &fq,
            topic.ros_type(),
            &hash,
            QOS_KEEP_LAST_10,
        ),
    )?);
    Ok(sub)
}

fn declare_token(session: &Session, key: String) -> Result<LivelinessToken, NodeError> {
    session
        .liveliness()
        .declare_token(key.clone())
        .wait()
        .map_err(|e| NodeError::Zenoh(format!("cannot declare the token {key}: {}", text_of(&e))))
}

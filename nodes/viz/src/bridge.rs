//! The Foxglove side of the bridge: the cell's topics as raw `cdr` channels with `ros2msg`
//! schemas (what `foxglove_bridge` serves, so the Foxglove app decodes them as ROS 2 messages),
//! the last sample of each latched topic replayed to every client that subscribes later (the
//! WebSocket protocol has no transient-local), and TCP_NODELAY for the server's connections.
//!
//! Samples arrive from DDS as typed messages and are written again as the CDR a ROS 2 publisher
//! puts on the wire (`bag::cdr`, encapsulation header included): byte for byte what the DDS
//! reader got, since both sides use the same plain little-endian CDR.

use foxglove::websocket::{ChannelView, Client, ServerListener};
use foxglove::{ChannelId, Context, PartialMetadata, RawChannel, Schema};
use packing_msgs::topics::{Qos, Topic};
use packing_msgs::RosMessage;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{SystemTime, UNIX_EPOCH};

/// One bridged topic: its Foxglove channel, and the last sample if the topic is latched.
pub struct Forward {
    pub channel: Arc<RawChannel>,
    latched: bool,
    last: Mutex<Option<(Vec<u8>, u64)>>,
}

impl Forward {
    /// Sends one sample (CDR with its header) to every subscribed client, stamped `log_time`
    /// (nanoseconds since the epoch: when it came in from DDS).
    pub fn send(&self, cdr: Vec<u8>, log_time: u64) {
        self.channel.log_with_meta(
            &cdr,
            PartialMetadata {
                log_time: Some(log_time),
            },
        );
        if self.latched {
            *self.last.lock().unwrap_or_else(PoisonError::into_inner) = Some((cdr, log_time));
        }
    }

    /// The kept sample, if the topic is latched and one came.
    pub fn last(&self) -> Option<(Vec<u8>, u64)> {
        self.last
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }
}

/// Every bridged topic, by Foxglove channel; the server's listener.
pub struct Bridge {
    context: Arc<Context>,
    by_channel: Mutex<HashMap<ChannelId, Arc<Forward>>>,
}

impl Bridge {
    /// A bridge whose channels live in `context` (the SDK's default one for the server).
    pub fn new(context: Arc<Context>) -> Arc<Bridge> {
        Arc::new(Bridge {
            context,
            by_channel: Mutex::new(HashMap::new()),
        })
    }

    pub fn context(&self) -> &Arc<Context> {
        &self.context
    }

    /// A channel for `topic` (shown to clients as `full_name`, the topic's resolved ROS name)
    /// with the message type's full definition as its schema.
    pub fn channel<M: RosMessage>(
        &self,
        topic: Topic<M>,
        full_name: &str,
    ) -> Result<Arc<Forward>, foxglove::FoxgloveError> {
        let channel = self
            .context
            .channel_builder(full_name)
            .message_encoding("cdr")
            .schema(Schema::new(
                M::ros_name(),
                "ros2msg",
                M::DEFINITION.as_bytes(),
            ))
            .build_raw()?;
        let forward = Arc::new(Forward {
            channel,
            latched: matches!(topic.qos, Qos::Latched(_)),
            last: Mutex::new(None),
        });
        self.by_channel
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .insert(forward.channel.id(), forward.clone());
        Ok(forward)
    }
}

impl ServerListener for Bridge {
    /// A client that subscribes to a latched topic gets its last sample at once, only it.
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        let forward = self
            .by_channel
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .get(&channel.id())
            .cloned();
        if let Some((cdr, log_time)) = forward.as_ref().and_then(|f| f.last()) {
            if let Some(forward) = forward {
                forward.channel.log_with_meta_to_sink(
                    &cdr,
                    PartialMetadata {
                        log_time: Some(log_time),
                    },
                    client.sink_id(),
                );
            }
        }
    }
}

/// Nanoseconds since the epoch, now.
pub fn now_nanos() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// Sets TCP_NODELAY on this process's listening TCP socket(s) on `port`; Linux copies the option
/// to every connection accepted from it. The Foxglove SDK binds its listener itself and does not
/// set it, and without it a client's WebSocket ping holds the next message back by a delayed
/// ACK (35-44 ms measured). Returns how many listening sockets were changed.
pub fn set_nodelay_on_listener(port: u16) -> std::io::Result<usize> {
    let mut changed = 0;
    for entry in std::fs::read_dir("/proc/self/fd")? {
        let Some(fd) = entry?
            .file_name()
            .to_str()
            .and_then(|n| n.parse::<libc::c_int>().ok())
        else {
            continue;
        };
        if is_listening_tcp_on(fd, port) {
            let on: libc::c_int = 1;
            // SAFETY: `fd` is an open socket of this process (checked above); the option value
            // is a c_int that lives across the call, its size passed with it.
            let rc = unsafe {
                libc::setsockopt(
                    fd,
                    libc::IPPROTO_TCP,
                    libc::TCP_NODELAY,
                    (&on as *const libc::c_int).cast(),
                    std::mem::size_of::<libc::c_int>() as libc::socklen_t,
                )
            };
            if rc != 0 {
                return Err(std::io::Error::last_os_error());
            }
            changed += 1;
        }
    }
    Ok(changed)
}

/// True if `fd` is a listening TCP socket (IPv4 or IPv6) bound to `port`.
fn is_listening_tcp_on(fd: libc::c_int, port: u16) -> bool {
    let int_option = |level, name| {
        let mut value: libc::c_int = 0;
        let mut len = std::mem::size_of::<libc::c_int>() as libc::socklen_t;
        // SAFETY: value and len are valid for writes of the sizes given; a descriptor that is
        // not a socket makes the call fail (ENOTSOCK), nothing else.
        let rc = unsafe {
            libc::getsockopt(
                fd,
                level,
                name,
                (&mut value as *mut libc::c_int).cast(),
                &mut len,
            )
        };
        (rc == 0).then_some(value)
    };
    if int_option(libc::SOL_SOCKET, libc::SO_TYPE) != Some(libc::SOCK_STREAM)
        || int_option(libc::SOL_SOCKET, libc::SO_ACCEPTCONN) != Some(1)
    {
        return false;
    }
    // SAFETY: sockaddr_storage is plain data, valid zeroed; getsockname writes at most `len`.
    let mut address: libc::sockaddr_storage = unsafe { std::mem::zeroed() };
    let mut len = std::mem::size_of::<libc::sockaddr_storage>() as libc::socklen_t;
    // SAFETY: as above; `address` outlives the call.
    let rc = unsafe {
        libc::getsockname(
            fd,
            (&mut address as *mut libc::sockaddr_storage).cast(),
            &mut len,
        )
    };
    if rc != 0 {
        return false;
    }
    let bound = match address.ss_family as libc::c_int {
        // SAFETY: the family says which sockaddr this storage holds.
        libc::AF_INET => unsafe {
            (*(&address as *const libc::sockaddr_storage).cast::<libc::sockaddr_in>()).sin_port
        },
        // SAFETY: as above.
        libc::AF_INET6 => unsafe {
            (*(&address as *const libc::sockaddr_storage).cast::<libc::sockaddr_in6>()).sin6_port
        },
        _ => return false,
    };
    u16::from_be(bound) == port
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{Read, Write};
    use std::os::fd::AsRawFd;

    #[test]
    fn connections_accepted_from_a_nodelay_listener_are_nodelay() {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let port = listener.local_addr().unwrap().port();
        assert!(is_listening_tcp_on(listener.as_raw_fd(), port));
        assert!(!is_listening_tcp_on(
            listener.as_raw_fd(),
            port.wrapping_add(1)
        ));
        assert_eq!(set_nodelay_on_listener(port).unwrap(), 1);
        let mut client = std::net::TcpStream::connect(("127.0.0.1", port)).unwrap();
        let (mut accepted, _) = listener.accept().unwrap();
        assert!(
            accepted.nodelay().unwrap(),
            "TCP_NODELAY is inherited on accept"
        );
        assert!(!is_listening_tcp_on(accepted.as_raw_fd(), port));
        client.write_all(b"x").unwrap();
        let mut byte = [0u8];
        accepted.read_exact(&mut byte).unwrap();
        assert_eq!(&byte, b"x");
    }

    #[test]
    fn latched_topics_keep_their_last_sample_and_others_do_not() {
        use packing_msgs::topics;
        // A private context, so tests do not share the global one.
        let bridge = Bridge::new(foxglove::Context::new());
        let description = bridge
            .channel(topics::ROBOT_DESCRIPTION, "/robot_description")
            .unwrap();
        let joints = bridge
            .channel(topics::JOINT_STATES, "/joint_states")
            .unwrap();
        description.send(vec![0, 1, 0, 0, 7], 5);
        description.send(vec![0, 1, 0, 0, 8], 6);
        joints.send(vec![0, 1, 0, 0, 9], 7);
        assert_eq!(description.last(), Some((vec![0, 1, 0, 0, 8], 6)));
        assert_eq!(joints.last(), None);
        let schema = description.channel.schema().unwrap();
        assert_eq!(schema.name, "std_msgs/msg/String");
        assert_eq!(schema.encoding, "ros2msg");
        assert_eq!(description.channel.message_encoding(), "cdr");
    }
}

//! The QoS profiles the cell uses, named by what they are for.

use ros2_client::qos::{Durability, History, QosProfile, WhenFull};

/// Reliable, volatile: commands and event streams.
pub fn reliable(depth: usize) -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth })
}

/// Reliable and transient-local: a late joiner still gets the last `depth` samples.
pub fn latched(depth: usize) -> QosProfile {
    reliable(depth).durability(Durability::TransientLocal)
}

/// Request and reply topics of services: reliable, deep enough for many callers at once.
pub fn service() -> QosProfile {
    reliable(100)
}

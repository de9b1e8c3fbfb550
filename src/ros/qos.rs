//! QoS profiles that rclpy's defaults (and `ros2 topic echo`) match: reliable, volatile,
//! keep-last. ros2-client's own defaults differ (depth 1; best-effort subscriptions).
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::QosProfile;

/// States, commands, statistics and services.
pub fn default_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// `/clock`: only the newest time matters (rclcpp's ClockQoS keeps 1, best effort, which a
/// reliable writer serves too).
pub fn clock_qos() -> QosProfile {
    default_qos().history(History::KeepLast { depth: 1 })
}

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

/// The lock-step protocol's own endpoints: the learner's state and status readers and
/// command writer, the sim's command reader. Best effort, because a hard-killed RustDDS peer stays in its
/// peers' discovery for its 50 s lease, and a reliable writer's send window waits for the
/// dead reader's acknowledgements all that time (each write blocks 100 ms). Lock-step needs
/// no reliability from DDS: the sim re-publishes an unanswered state after 200 ms and the
/// client answers it again. rclpy's reliable publishers still match a best-effort reader.
pub fn lock_step_qos() -> QosProfile {
    default_qos().reliability_best_effort()
}

/// `/clock`: only the newest time matters (rclcpp's ClockQoS keeps 1, best effort, which a
/// reliable writer serves too).
pub fn clock_qos() -> QosProfile {
    default_qos().history(History::KeepLast { depth: 1 })
}

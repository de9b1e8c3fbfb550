//! A topic written at most so often and only while someone reads it: a picture (markers, an
//! image) costs more than a step, and in lock-step the sim steps thousands of times a second.
use std::cell::Cell;
use std::time::{Duration, Instant};

use ros2_client::Message;

use crate::ros::graph::rmw::node::Node;
use crate::ros::graph::rmw::pubsub::Publisher;

/// A writer of pictures at most `1 / period` a second, and none while no one subscribes.
pub struct ThrottledWriter<M: Message> {
    writer: Publisher<M>,
    /// The topic's full name, to ask discovery whether anyone reads it.
    topic: String,
    period: Duration,
    last: Cell<Option<Instant>>,
}

impl<M: Message> ThrottledWriter<M> {
    pub fn new(writer: Publisher<M>, topic: String, hz: f64) -> Self {
        ThrottledWriter {
            writer,
            topic,
            period: Duration::from_secs_f64(1.0 / hz),
            last: Cell::new(None),
        }
    }

    /// Writes what `make` makes if the period has passed since the last try and someone
    /// subscribes; `make` is not called otherwise.
    pub fn offer(&self, node: &Node, make: impl FnOnce() -> M) {
        let now = Instant::now();
        if self.last.get().is_some_and(|t| now - t < self.period) {
            return;
        }
        self.last.set(Some(now));
        if node.subscription_count(&self.topic) > 0 {
            let _ = self.writer.publish(make());
        }
    }
}

"""Reads a TensorBoard log folder with TensorBoard's own reader and prints RESULT {tag:
[[step, value], ...]}: what TensorBoard would plot."""
import json
import sys

from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

acc = EventAccumulator(sys.argv[1], size_guidance={"scalars": 0})
acc.Reload()
print("RESULT", json.dumps({tag: [[e.step, e.value] for e in acc.Scalars(tag)] for tag in acc.Tags()["scalars"]}))

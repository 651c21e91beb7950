"""A ROS 2 peer on Eclipse Cyclone DDS: publishes an Order on rt/orders and prints what the cell
answers on rt/order_status (and rt/packing_sequence with --sequence). Exits 0 once it has heard
the status (and the sequence, if asked); 1 on timeout."""
import argparse
import sys
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from packing_types import STATES, Order, OrderStatus, PackingSequence, Time, no_layout


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("items", nargs="+")
    parser.add_argument("--order-id", required=True)
    parser.add_argument("--timeout", type=float, default=20)
    parser.add_argument("--sequence", action="store_true", help="also wait for the packing sequence")
    args = parser.parse_args()

    participant = DomainParticipant(0)
    reliable = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(100))
    latched = Qos(
        Policy.Reliability.Reliable(duration(seconds=1)),
        Policy.Durability.TransientLocal,
        Policy.History.KeepLast(100),
    )
    writer = DataWriter(participant, Topic(participant, "rt/orders", Order), qos=reliable)
    statuses = DataReader(participant, Topic(participant, "rt/order_status", OrderStatus), qos=latched)
    sequences = DataReader(participant, Topic(participant, "rt/packing_sequence", PackingSequence), qos=latched)

    deadline = time.time() + args.timeout
    while writer.get_matched_subscriptions() == [] and time.time() < deadline:
        time.sleep(0.05)
    now = time.time()
    writer.write(Order(Time(int(now), int(now % 1 * 1e9)), args.order_id, args.items, no_layout()))

    heard_status = heard_sequence = False
    while time.time() < deadline and not (heard_status and (heard_sequence or not args.sequence)):
        for status in statuses.take(N=100):
            if status.order_id == args.order_id:
                print(f"status {status.order_id} {STATES.get(status.state, status.state)} {status.reason}", flush=True)
                heard_status = True
        for sequence in sequences.take(N=100):
            if sequence.order_id == args.order_id:
                print(f"sequence {sequence.order_id} {sequence.method}: {', '.join(sequence.objects)}", flush=True)
                heard_sequence = True
        time.sleep(0.02)
    return 0 if heard_status and (heard_sequence or not args.sequence) else 1


if __name__ == "__main__":
    sys.exit(main())

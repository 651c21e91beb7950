"""A ROS 2 executor on Eclipse Cyclone DDS that is not arm_sim: orders on rt/orders, then packs
the order by asking /next_object (what) and /place_object (where) before each object, keeping
only its own bookkeeping (what it put where: the predicted settled poses). Both services in the
rmw_cyclonedds mapping (the nodes run with service_mapping:=cyclone). Prints one line a placed
object, `placed <name> <x> <y> <z> <result>`, then `done <n>`; exits 0 when every object has a
place, 1 on a timeout or an error."""
import argparse
import random
import sys
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from packing_types import Order, OrderStatus, Time, no_layout
from place_types import (
    Header,
    NextObjectRequest,
    NextObjectResponse,
    PlaceObjectRequest,
    PlaceObjectResponse,
    Point,
    Pose,
    Quaternion,
)


class Service:
    """A client of one service: sends a request, waits for the response with its sequence number."""

    def __init__(self, participant, name, request, response, guid):
        qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(10))
        self.writer = DataWriter(participant, Topic(participant, f"rq/{name}Request", request), qos=qos)
        self.reader = DataReader(participant, Topic(participant, f"rr/{name}Reply", response), qos=qos)
        self.guid = guid
        self.sequence = 0

    def call(self, make, timeout):
        deadline = time.time() + timeout
        while (not self.writer.get_matched_subscriptions() or not self.reader.get_matched_publications()) and time.time() < deadline:
            time.sleep(0.05)
        self.sequence += 1
        header = Header(self.guid, 0, self.sequence)
        self.writer.write(make(header))
        while time.time() < deadline:
            for answer in self.reader.take(N=10):
                h = answer.header
                if list(h.guid_second_half) == list(self.guid) and h.sequence_number_low == self.sequence:
                    return answer
            time.sleep(0.005)
        raise TimeoutError("no answer")


def pose(x, y, z):
    return Pose(Point(x, y, z), Quaternion(0.0, 0.0, 0.0, 1.0))


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("items", nargs="+")
    parser.add_argument("--order-id", required=True)
    parser.add_argument("--timeout", type=float, default=60)
    args = parser.parse_args()

    participant = DomainParticipant(0)
    guid = [random.randrange(256) for _ in range(8)]
    latched = Qos(
        Policy.Reliability.Reliable(duration(seconds=1)),
        Policy.Durability.TransientLocal,
        Policy.History.KeepLast(100),
    )
    reliable = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(100))
    orders = DataWriter(participant, Topic(participant, "rt/orders", Order), qos=reliable)
    statuses = DataReader(participant, Topic(participant, "rt/order_status", OrderStatus), qos=latched)
    next_object = Service(participant, "next_object", NextObjectRequest, NextObjectResponse, guid)
    place_object = Service(participant, "place_object", PlaceObjectRequest, PlaceObjectResponse, guid)

    deadline = time.time() + args.timeout
    while orders.get_matched_subscriptions() == [] and time.time() < deadline:
        time.sleep(0.05)
    now = time.time()
    orders.write(Order(Time(int(now), int(now % 1 * 1e9)), args.order_id, args.items, no_layout()))
    planned = False
    while not planned and time.time() < deadline:
        planned = any(s.order_id == args.order_id and s.state == 3 for s in statuses.take(N=100))
        time.sleep(0.02)
    if not planned:
        print("not planned", flush=True)
        return 1

    packed = []  # (name, settled pose)
    while True:
        left = max(1.0, deadline - time.time())
        answer = next_object.call(
            lambda h: NextObjectRequest(h, args.order_id, [n for n, _ in packed], no_layout()), left)
        if not answer.ok:
            print(f"next_object: {answer.error}", flush=True)
            return 1
        if answer.done:
            break
        place = place_object.call(lambda h: PlaceObjectRequest(
            h, answer.object, pose(-0.4, 0.5, 0.05), "box",
            [n for n, _ in packed], [p for _, p in packed],
            list(answer.remaining), [], [], -1.0, -1, False, 0.0, ""), max(1.0, deadline - time.time()))
        if not place.ok or place.result != 0:
            print(f"place_object {answer.object}: {place.error or place.reason}", flush=True)
            return 1
        p = place.settled_pose.position
        print(f"placed {answer.object} {p.x:.4f} {p.y:.4f} {p.z:.4f} {place.face_up}", flush=True)
        packed.append((answer.object, place.settled_pose))
    print(f"done {len(packed)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

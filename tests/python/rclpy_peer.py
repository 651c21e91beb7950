"""A real ROS 2 client (rclpy, Jazzy wheels, Fast DDS) checking the cell's interfaces. Each
subcommand prints one JSON object on stdout for the Rust test to assert on; it exits non-zero
with the reason on stderr when what it waits for never comes.

  graph NODE...             the nodes' endpoints: type and type hash, and rclpy's own hash of
                            each type (what a publisher of its own announces)
  params NODE NAME BAD      list, get and describe NODE's parameters; set NAME to BAD (a string)
  clock NODE SECONDS        publish rosgraph_msgs/Clock at SECONDS, make NODE publish a parameter
                            event, and report that event's stamp (sim time when use_sim_time)
  order ID ITEM...          order ITEMs on /orders, follow /order_status, /packing_sequence and
                            /placements to a final status, then ask /next_object
  pack ID ITEM...           send ITEMs as a /pack_order goal, print its feedback and result
  pack --cancel-after N ID ITEM...
                            the same, canceling the goal once N objects are placed
  controllers               send a control_msgs FollowJointTrajectory goal to
                            /arm_controller/follow_joint_trajectory and a GripperCommand goal to
                            /gripper_controller/gripper_cmd, print their feedback and results
  drive_arm                 drive arm_sim's simulated hardware as MoveIt would: a trajectory to
                            a joint configuration, one with a wrong joint name, the gripper
                            closed on nothing, a trajectory canceled mid-motion
"""
import json
import sys
import time

import rclpy
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rcl_interfaces.msg import ParameterEvent
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters
from rosgraph_msgs.msg import Clock
from packing_msgs.msg import Order, OrderStatus, PackingSequence, PlacementResult
from packing_msgs.srv import NextObject
from packing_msgs.action import PackOrder
from rclpy.action import ActionClient

WAIT = 60.0
LATCHED = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
FINAL = {OrderStatus.REJECTED, OrderStatus.DONE, OrderStatus.FAILED}
# A reason code's name, from the constants OrderStatus.msg declares (REASON_BOX_FULL, ...).
REASONS = {getattr(OrderStatus, n): n for n in dir(OrderStatus) if n.startswith("REASON_")}


def fail(reason):
    print(reason, file=sys.stderr)
    sys.exit(1)


def spin_until(node, done, what, timeout=WAIT):
    deadline = time.monotonic() + timeout
    while not done():
        if time.monotonic() > deadline:
            fail(f"timed out waiting for {what}")
        rclpy.spin_once(node, timeout_sec=0.05)


def call(node, service_type, name, request):
    client = node.create_client(service_type, name)
    if not client.wait_for_service(timeout_sec=WAIT):
        fail(f"no {name} service")
    future = client.call_async(request)
    spin_until(node, future.done, f"an answer from {name}")
    return future.result()


def hash_of(info):
    return str(info.topic_type_hash)


def graph(node, names):
    spin_until(node, lambda: set(names) <= set(node.get_node_names()), f"nodes {names}")
    time.sleep(2.0)  # every endpoint of theirs discovered, not just the participants
    endpoints, own = [], {}
    probes = []
    for topic, types in node.get_topic_names_and_types(no_demangle=True):
        for kind, infos in (("publisher", node.get_publishers_info_by_topic(topic, no_mangle=True)),
                            ("subscription", node.get_subscriptions_info_by_topic(topic, no_mangle=True))):
            for info in infos:
                if info.node_name == node.get_name():
                    continue
                endpoints.append({"topic": topic, "kind": kind, "node": info.node_name,
                                  "type": info.topic_type, "hash": hash_of(info)})
    # rclpy's own hash of each type it can import: a publisher of its own announces it.
    # A service's request and reply topics announce its request's and its response's hashes.
    for topic_type in sorted({e["type"] for e in endpoints}):
        kind, interface = importable(topic_type)
        if interface is None:
            continue
        probe = f"/hash_probe_{len(probes)}"
        if kind == "msg":
            probes.append(node.create_publisher(interface, probe, 1))
            info = node.get_publishers_info_by_topic(probe)
        elif topic_type.endswith("_Request_"):
            probes.append(node.create_client(interface, probe))
            info = node.get_publishers_info_by_topic(f"rq{probe}Request", no_mangle=True)
        else:
            probes.append(node.create_client(interface, probe))
            info = node.get_subscriptions_info_by_topic(f"rr{probe}Reply", no_mangle=True)
        own[topic_type] = hash_of(info[0])
    print(json.dumps({"endpoints": endpoints, "rclpy": own}))


def importable(dds_type):
    """`packing_msgs::msg::dds_::Order_` -> ("msg", the rclpy class); a service's
    `..._Request_` / `..._Response_` -> ("srv", the service class); None when rclpy lacks it."""
    parts = dds_type.split("::")
    if len(parts) != 4 or parts[1] not in ("msg", "srv", "action"):
        return None, None
    name = parts[3][:-1]
    if parts[1] == "action":  # PackOrder_SendGoal_Request: a service or message of the action's
        action, part = name.split("_", 1)
        try:
            impl = getattr(__import__(f"{parts[0]}.action", fromlist=[action]), action).Impl
        except (ImportError, AttributeError):
            return None, None
        if part == "FeedbackMessage":
            return "msg", impl.FeedbackMessage
        service = impl.SendGoalService if part.startswith("SendGoal") else impl.GetResultService
        return "srv", service
    if parts[1] == "srv":
        name = name.rsplit("_", 1)[0]
    try:
        module = __import__(f"{parts[0]}.{parts[1]}", fromlist=[name])
        return parts[1], getattr(module, name)
    except (ImportError, AttributeError):
        return None, None


def params(node, target, name, bad):
    listed = call(node, ListParameters, f"/{target}/list_parameters", ListParameters.Request())
    names = list(listed.result.names)
    got = call(node, GetParameters, f"/{target}/get_parameters", GetParameters.Request(names=names))
    described = call(node, DescribeParameters, f"/{target}/describe_parameters",
                     DescribeParameters.Request(names=names))
    refused = call(node, SetParameters, f"/{target}/set_parameters", SetParameters.Request(
        parameters=[Parameter(name, value=bad).to_parameter_msg()]))
    print(json.dumps({
        "names": names,
        "types": [v.type for v in got.values],
        "described": [d.name for d in described.descriptors],
        "set_ok": refused.results[0].successful,
        "set_reason": refused.results[0].reason,
    }))


def clock(node, target, seconds):
    events = []
    node.create_subscription(ParameterEvent, "/parameter_events",
                             lambda e: events.append(e) if e.node == f"/{target}" else None, 100)
    publisher = node.create_publisher(Clock, "/clock", 10)
    stamp = Clock()
    stamp.clock.sec, stamp.clock.nanosec = int(seconds), int((seconds % 1) * 1e9)
    spin_until(node, lambda: publisher.get_subscription_count() > 0, "a /clock subscriber")
    for _ in range(20):  # a few, so the node's best-effort clock reader has one for sure
        publisher.publish(stamp)
        rclpy.spin_once(node, timeout_sec=0.05)
    # Setting use_sim_time to what it is makes the node publish a parameter event, stamped now.
    result = call(node, SetParameters, f"/{target}/set_parameters", SetParameters.Request(
        parameters=[Parameter("use_sim_time", value=True).to_parameter_msg()]))
    if not result.results[0].successful:
        fail(f"use_sim_time refused: {result.results[0].reason}")
    spin_until(node, lambda: events, f"a parameter event of /{target}")
    event = events[-1]
    print(json.dumps({"stamp": event.stamp.sec + event.stamp.nanosec * 1e-9}))


def order(node, order_id, items):
    statuses, sequences, placements = [], [], []
    mine = lambda store: (lambda m: store.append(m) if m.order_id == order_id else None)
    node.create_subscription(OrderStatus, "/order_status", mine(statuses), LATCHED)
    node.create_subscription(PackingSequence, "/packing_sequence", mine(sequences), LATCHED)
    node.create_subscription(PlacementResult, "/placements", mine(placements),
                             QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                                        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    publisher = node.create_publisher(Order, "/orders", 10)
    spin_until(node, lambda: publisher.get_subscription_count() > 0, "an /orders subscriber")
    publisher.publish(Order(order_id=order_id, items=items))
    final = lambda: any(s.state in FINAL for s in statuses)
    spin_until(node, final, f"a final status of {order_id}", timeout=300.0)
    # Placements go out before the final status; give the last of them a moment.
    spin_until(node, lambda: len({p.index for p in placements}) >= len(items)
               or statuses[-1].state != OrderStatus.DONE, "every placement", timeout=10.0)
    answer = call(node, NextObject, "/next_object", NextObject.Request(order_id=order_id))
    print(json.dumps({
        "states": [s.state for s in statuses],
        "reason": statuses[-1].reason,
        "reason_code": REASONS.get(statuses[-1].reason_code),
        "sequence": list(sequences[0].objects) if sequences else [],
        # The last one at each index counts (one sent again says its object moved since).
        "placements": [{"object": p.object, "in_box": p.in_box}
                       for p in sorted({p.index: p for p in placements}.values(),
                                       key=lambda p: p.index)],
        "next_object": {"ok": answer.ok, "error": answer.error, "object": answer.object,
                        "done": answer.done},
    }))


def pack(node, order_id, items, cancel_after=None):
    client = ActionClient(node, PackOrder, "/pack_order")
    if not client.wait_for_server(timeout_sec=WAIT):
        fail("no /pack_order action server")
    feedback, sent = [], time.monotonic()
    def heard(message):
        f = message.feedback
        # lag_ms: the last placement's stamp (when its object had settled) to this feedback here.
        lag = time.time() - (f.last.stamp.sec + f.last.stamp.nanosec * 1e-9)
        feedback.append({"state": f.state, "placed": f.placed, "total": f.total,
                         "current": f.current, "last": f.last.object,
                         "at_s": round(time.monotonic() - sent, 3),
                         "lag_ms": round(lag * 1000.0, 2) if f.last.object else None})
    goal_future = client.send_goal_async(PackOrder.Goal(order_id=order_id, items=items),
                                         feedback_callback=heard)
    spin_until(node, goal_future.done, "the goal's answer")
    handle = goal_future.result()
    if not handle.accepted:
        return {"accepted": False}
    result_future = handle.get_result_async()
    canceled = None
    while not result_future.done():
        rclpy.spin_once(node, timeout_sec=0.05)
        if cancel_after is not None and canceled is None and feedback and \
                feedback[-1]["placed"] >= cancel_after:
            canceled = handle.cancel_goal_async()
        if time.monotonic() - sent > 300.0:
            fail("no result within 300 s")
    if canceled is not None:
        spin_until(node, canceled.done, "the cancel's answer")
    # Feedback comes on a topic of its own, so what was sent just before the result can arrive
    # after it: take in what is still on its way.
    drained = time.monotonic() + 0.3
    spin_until(node, lambda: time.monotonic() > drained, "the feedback on its way")
    wrapped = result_future.result()
    result = wrapped.result
    return {
        "accepted": True,
        "status": wrapped.status,
        "state": result.state,
        "reason": result.reason,
        "reason_code": REASONS.get(result.reason_code),
        "placements": [{"object": p.object, "index": p.index, "in_box": p.in_box}
                       for p in result.placements],
        "feedback": feedback,
        "cancel_accepted": bool(canceled.result().goals_canceling) if canceled else None,
    }


def goal_round_trip(node, action_type, name, goal):
    """Sends `goal` to the action `name`: (accepted, status, result, [feedback])"""
    client = ActionClient(node, action_type, name)
    if not client.wait_for_server(timeout_sec=WAIT):
        fail(f"no {name} action server")
    feedback = []
    goal_future = client.send_goal_async(goal, feedback_callback=lambda m: feedback.append(m.feedback))
    spin_until(node, goal_future.done, f"{name}'s answer to the goal")
    handle = goal_future.result()
    if not handle.accepted:
        return False, None, None, feedback
    result_future = handle.get_result_async()
    spin_until(node, result_future.done, f"{name}'s result")
    drained = time.monotonic() + 0.3  # feedback still on its way (a topic of its own)
    spin_until(node, lambda: time.monotonic() > drained, "the feedback on its way")
    wrapped = result_future.result()
    return True, wrapped.status, wrapped.result, feedback


def controllers(node):
    # Imported here: only this command needs control_msgs and trajectory_msgs.
    from builtin_interfaces.msg import Duration
    from control_msgs.action import FollowJointTrajectory, GripperCommand
    from control_msgs.msg import JointTolerance
    from trajectory_msgs.msg import JointTrajectoryPoint
    goal = FollowJointTrajectory.Goal()
    goal.trajectory.header.frame_id = "base_link"
    goal.trajectory.joint_names = ["shoulder", "elbow"]
    goal.trajectory.points = [
        JointTrajectoryPoint(positions=[0.1, 0.2], velocities=[0.0, 0.5],
                             time_from_start=Duration(sec=1)),
        JointTrajectoryPoint(positions=[0.3, 0.4], time_from_start=Duration(sec=2, nanosec=500)),
    ]
    goal.goal_tolerance = [JointTolerance(name="elbow", position=0.01)]
    goal.goal_time_tolerance = Duration(sec=3)
    accepted, status, result, feedback = goal_round_trip(
        node, FollowJointTrajectory, "/arm_controller/follow_joint_trajectory", goal)
    follow = {"accepted": accepted, "status": status,
              "error_code": result.error_code if result else None,
              "error_string": result.error_string if result else None,
              "feedback": [{"joint_names": list(f.joint_names),
                            "desired": list(f.desired.positions),
                            "desired_at": [f.desired.time_from_start.sec,
                                           f.desired.time_from_start.nanosec],
                            "frame_id": f.header.frame_id} for f in feedback]}
    command = GripperCommand.Goal()
    command.command.position = 0.04
    command.command.max_effort = 20.0
    accepted, status, result, feedback = goal_round_trip(
        node, GripperCommand, "/gripper_controller/gripper_cmd", command)
    gripper = {"accepted": accepted, "status": status,
               "position": result.position if result else None,
               "effort": result.effort if result else None,
               "reached_goal": result.reached_goal if result else None,
               "feedback": [{"position": f.position, "reached_goal": f.reached_goal}
                            for f in feedback]}
    print(json.dumps({"follow": follow, "gripper": gripper}))


def drive_arm(node):
    from builtin_interfaces.msg import Duration
    from control_msgs.action import FollowJointTrajectory, GripperCommand
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectoryPoint
    states = []
    node.create_subscription(JointState, "/joint_states", states.append, 10)
    spin_until(node, lambda: states, "/joint_states")
    joints = [n for n in states[-1].name if "finger" not in n]

    def now():
        s = states[-1]
        return [s.position[list(s.name).index(n)] for n in joints]

    def pause(seconds):
        until = time.monotonic() + seconds
        spin_until(node, lambda: time.monotonic() > until, "a pause")

    def to(q, sec):
        return JointTrajectoryPoint(positions=q, velocities=[0.0] * len(q),
                                    time_from_start=Duration(sec=sec))

    def goal(names, points):
        g = FollowJointTrajectory.Goal()
        g.trajectory.joint_names = names
        g.trajectory.points = points
        return g

    arm_name = "/arm_controller/follow_joint_trajectory"
    start = now()
    target = [q + d for q, d in zip(start, [0.3, -0.2, 0.25, 0.1, 0.0, -0.2])]
    _, status, result, feedback = goal_round_trip(
        node, FollowJointTrajectory, arm_name, goal(joints, [to(start, 0), to(target, 2)]))
    pause(0.3)
    moved = {"status": status, "error_code": result.error_code, "feedback": len(feedback),
             "off_by": max(abs(a - b) for a, b in zip(now(), target))}
    wrong_names = ["shoulder"] + joints[1:]
    _, status, result, _ = goal_round_trip(
        node, FollowJointTrajectory, arm_name, goal(wrong_names, [to(target, 1)]))
    wrong = {"status": status, "error_code": result.error_code,
             "error_string": result.error_string}
    close = GripperCommand.Goal()
    close.command.position = 0.0
    close.command.max_effort = 20.0
    _, status, result, _ = goal_round_trip(
        node, GripperCommand, "/gripper_controller/gripper_cmd", close)
    gripper = {"status": status, "position": result.position, "stalled": result.stalled,
               "reached_goal": result.reached_goal}
    print(json.dumps({"moved": moved, "wrong_names": wrong, "gripper": gripper,
                      "canceled": cancel_mid_motion(node, arm_name, goal(joints, [to(start, 4)]),
                                                    now, pause, start)}))


def cancel_mid_motion(node, name, goal, now, pause, target):
    from control_msgs.action import FollowJointTrajectory
    client = ActionClient(node, FollowJointTrajectory, name)
    if not client.wait_for_server(timeout_sec=WAIT):
        fail(f"no {name} action server")
    goal_future = client.send_goal_async(goal)
    spin_until(node, goal_future.done, f"{name}'s answer to the goal")
    handle = goal_future.result()
    result_future = handle.get_result_async()
    pause(1.0)
    canceling = handle.cancel_goal_async()
    spin_until(node, canceling.done, "the cancel's answer")
    spin_until(node, result_future.done, f"{name}'s result")
    pause(0.3)
    stopped = now()
    pause(0.5)
    later = now()
    return {"status": result_future.result().status,
            "cancel_accepted": bool(canceling.result().goals_canceling),
            "moved_after": max(abs(a - b) for a, b in zip(later, stopped)),
            "short_of_goal": max(abs(a - b) for a, b in zip(stopped, target))}


def main():
    command, args = sys.argv[1], sys.argv[2:]
    rclpy.init()
    node = rclpy.create_node("rclpy_peer")
    try:
        if command == "graph":
            graph(node, args)
        elif command == "params":
            params(node, args[0], args[1], args[2])
        elif command == "clock":
            clock(node, args[0], float(args[1]))
        elif command == "order":
            order(node, args[0], args[1:])
        elif command == "pack" and args[0] == "--cancel-after":
            print(json.dumps(pack(node, args[2], args[3:], cancel_after=int(args[1]))))
        elif command == "pack":
            print(json.dumps(pack(node, args[0], args[1:])))
        elif command == "controllers":
            controllers(node)
        elif command == "drive_arm":
            drive_arm(node)
        else:
            fail(f"unknown command {command}")
    finally:
        node.destroy_node()
        rclpy.shutdown()


if __name__ == "__main__":
    main()

"""Round trip of a NextObject call from rclpy: one warm client making --calls calls one after
another, to the cell's planner (/next_object) and, for comparison, to a NextObject server written
in rclpy (started here in its own process, answering at once). Each side spins its own executor.
Prints one JSON line: p50 / p99 ms of each. Needs a running planner."""
import argparse
import json
import multiprocessing
import threading
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor


def rclpy_server(ready):
    from packing_msgs.srv import NextObject
    rclpy.init()
    node = rclpy.create_node("rclpy_next_object")
    node.create_service(NextObject, "/rclpy_next_object", lambda request, response: response)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    ready.set()
    try:
        executor.spin()
    except rclpy.executors.ExternalShutdownException:  # terminated by the bench
        pass


def spin_quietly(executor):
    try:
        executor.spin()
    except rclpy.executors.ExternalShutdownException:  # rclpy.shutdown() at the end
        pass


def round_trips(node, service, calls):
    from packing_msgs.srv import NextObject
    client = node.create_client(NextObject, service)
    if not client.wait_for_service(timeout_sec=30.0):
        raise SystemExit(f"no {service}")
    times = []
    for k in range(calls + 20):
        start = time.perf_counter()
        client.call(NextObject.Request(order_id="no such order"), timeout_sec=10.0)
        if k >= 20:  # the first calls warm the client up
            times.append((time.perf_counter() - start) * 1000.0)
    times.sort()
    at = lambda q: round(times[min(len(times) - 1, int(q * len(times)))], 3)
    return {"p50_ms": at(0.5), "p99_ms": at(0.99)}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--calls", type=int, default=1000)
    args = parser.parse_args()
    multiprocessing.set_start_method("spawn")
    ready = multiprocessing.Event()
    server = multiprocessing.Process(target=rclpy_server, args=(ready,), daemon=True)
    server.start()
    ready.wait(30.0)
    rclpy.init()
    node = rclpy.create_node("round_trip_bench")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    # The executor spins in its own thread, as in a ROS 2 application; calls wait on their reply.
    threading.Thread(target=spin_quietly, args=(executor,), daemon=True).start()
    out = {"planner": round_trips(node, "/next_object", args.calls),
           "rclpy_server": round_trips(node, "/rclpy_next_object", args.calls)}
    print(json.dumps(out))
    node.destroy_node()
    rclpy.shutdown()
    server.terminate()


if __name__ == "__main__":
    main()

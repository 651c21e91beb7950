"""Round trip of a NextObject call from rclpy (one warm client, --calls calls one after another),
to the cell's planner (/next_object) and, for comparison, to a NextObject server written in rclpy
itself (started here in its own process, answering at once). Prints one JSON line: p50 / p99 ms
of each. Needs a running planner."""
import argparse
import json
import multiprocessing
import time

import rclpy
from packing_msgs.srv import NextObject


def rclpy_server(ready):
    rclpy.init()
    node = rclpy.create_node("rclpy_next_object")
    node.create_service(NextObject, "/rclpy_next_object",
                        lambda request, response: response)
    ready.set()
    rclpy.spin(node)


def round_trips(node, service, calls):
    client = node.create_client(NextObject, service)
    if not client.wait_for_service(timeout_sec=30.0):
        raise SystemExit(f"no {service}")
    times = []
    for k in range(calls + 10):
        start = time.perf_counter()
        future = client.call_async(NextObject.Request(order_id="no such order"))
        rclpy.spin_until_future_complete(node, future, timeout_sec=10.0)
        if not future.done():
            raise SystemExit(f"{service}: no answer")
        if k >= 10:  # the first calls warm the client up
            times.append((time.perf_counter() - start) * 1000.0)
    times.sort()
    at = lambda q: round(times[min(len(times) - 1, int(q * len(times)))], 3)
    return {"p50_ms": at(0.5), "p99_ms": at(0.99)}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--calls", type=int, default=1000)
    args = parser.parse_args()
    ready = multiprocessing.Event()
    server = multiprocessing.Process(target=rclpy_server, args=(ready,), daemon=True)
    server.start()
    ready.wait(30.0)
    rclpy.init()
    node = rclpy.create_node("round_trip_bench")
    out = {"planner": round_trips(node, "/next_object", args.calls),
           "rclpy_server": round_trips(node, "/rclpy_next_object", args.calls)}
    print(json.dumps(out))
    node.destroy_node()
    rclpy.shutdown()
    server.terminate()


if __name__ == "__main__":
    main()

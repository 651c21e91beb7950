"""Fresh rclpy clients, each calling /next_object once right after wait_for_service: how long
each first call takes. Prints one JSON line: {"calls", "late" (over --late-ms), "p50_ms", "p99_ms",
"max_ms"}. Every client is a new context, so a new DDS participant, as a new process would be."""
import argparse
import json
import time

import rclpy
from packing_msgs.srv import NextObject


def first_call(service, timeout):
    context = rclpy.context.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node("first_call", context=context)
        client = node.create_client(NextObject, service)
        if not client.wait_for_service(timeout_sec=timeout):
            raise SystemExit(f"{service} did not appear within {timeout} s")
        start = time.perf_counter()
        future = client.call_async(NextObject.Request(order_id="no such order"))
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        executor.spin_until_future_complete(future, timeout_sec=timeout)
        if not future.done():
            raise SystemExit(f"{service}: no answer within {timeout} s")
        return (time.perf_counter() - start) * 1000.0
    finally:
        rclpy.shutdown(context=context)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--calls", type=int, default=30)
    parser.add_argument("--service", default="/next_object")
    parser.add_argument("--late-ms", type=float, default=100.0)
    parser.add_argument("--timeout", type=float, default=20.0)
    args = parser.parse_args()
    times = sorted(first_call(args.service, args.timeout) for _ in range(args.calls))
    at = lambda q: times[min(len(times) - 1, int(q * len(times)))]
    print(json.dumps({
        "calls": len(times),
        "late": sum(t > args.late_ms for t in times),
        "p50_ms": round(at(0.5), 2),
        "p99_ms": round(at(0.99), 2),
        "max_ms": round(times[-1], 2),
    }))


if __name__ == "__main__":
    main()

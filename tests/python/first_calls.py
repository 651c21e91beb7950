"""Fresh rclpy clients, each calling a service once right after wait_for_service: how long each
first call takes. Prints one JSON line: {"calls", "late" (over --late-ms), "p50_ms", "p99_ms",
"max_ms"}. Every client is a new context, so a new DDS participant, as a new process would be.
--service /next_object (default) needs packing_msgs; a parameter service such as
/planner/list_parameters needs only rcl_interfaces, so any ROS 2 distribution's rclpy can run it."""
import argparse
import json
import time

import rclpy


def request_for(service):
    """The service type and a request for it: NextObject, or a node's list_parameters."""
    if service.endswith("/list_parameters"):
        from rcl_interfaces.srv import ListParameters
        return ListParameters, ListParameters.Request()
    from packing_msgs.srv import NextObject
    return NextObject, NextObject.Request(order_id="no such order")


def first_call(service, timeout):
    context = rclpy.context.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node("first_call", context=context)
        service_type, request = request_for(service)
        client = node.create_client(service_type, service)
        if not client.wait_for_service(timeout_sec=timeout):
            raise SystemExit(f"{service} did not appear within {timeout} s")
        start = time.perf_counter()
        future = client.call_async(request)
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

"""/pack_order latency from rclpy: goal sent -> first feedback, and object settled (its
placement's stamp) -> the feedback naming it, over --goals orders of --items. Prints one JSON
line with p50 / p99 of each, in ms. Needs a running cell (intake, planner, arm_sim)."""
import argparse
import json

import rclpy
from rclpy_peer import pack

ITEMS = ["058 golf ball", "007 tuna fish can", "013 apple", "018 plum", "017 orange",
         "005 tomato soup can", "012 strawberry", "014 lemon"]


def quantiles(values):
    values = sorted(values)
    at = lambda q: values[min(len(values) - 1, int(q * len(values)))]
    return {"n": len(values), "p50_ms": round(at(0.5), 2), "p99_ms": round(at(0.99), 2)}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--goals", type=int, default=10)
    parser.add_argument("--items", type=int, default=5)
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node("pack_order_bench")
    first, settled = [], []
    for k in range(args.goals):
        out = pack(node, f"bench-{k}", ITEMS[:args.items])
        if out.get("state") != 5:
            raise SystemExit(f"bench-{k} did not end DONE: {out}")
        feedback = out["feedback"]
        first.append(feedback[0]["at_s"] * 1000.0)
        seen = set()
        for f in feedback:
            if f["lag_ms"] is not None and f["placed"] not in seen:
                seen.add(f["placed"])
                settled.append(f["lag_ms"])
    print(json.dumps({"goal_to_first_feedback": quantiles(first),
                      "settled_to_feedback": quantiles(settled)}))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()

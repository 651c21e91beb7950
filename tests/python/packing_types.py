"""packing_msgs and the ROS 2 types they use, as Cyclone DDS (Python) sees them.

ROS 2 maps `packing_msgs/msg/Order` to the DDS type `packing_msgs::msg::dds_::Order_` on topic
`rt/orders`; plain CDR, fields in the order of the .msg files.
"""
from dataclasses import dataclass

from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import float64, int32, sequence, uint8, uint32


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Order(IdlStruct, typename="packing_msgs::msg::dds_::Order_"):
    stamp: Time
    order_id: str
    items: sequence[str]


@dataclass
class OrderStatus(IdlStruct, typename="packing_msgs::msg::dds_::OrderStatus_"):
    stamp: Time
    order_id: str
    state: uint8
    reason: str


@dataclass
class PackingSequence(IdlStruct, typename="packing_msgs::msg::dds_::PackingSequence_"):
    stamp: Time
    order_id: str
    method: str
    objects: sequence[str]
    scores: sequence[float64]


STATES = {1: "ACCEPTED", 2: "REJECTED", 3: "PLANNED", 4: "EXECUTING", 5: "DONE", 6: "FAILED"}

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
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64
    y: float64
    z: float64
    w: float64


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point
    orientation: Quaternion


@dataclass
class StdHeader(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class PoseArray(IdlStruct, typename="geometry_msgs::msg::dds_::PoseArray_"):
    header: StdHeader
    poses: sequence[Pose]


def no_layout():
    """An Order's or a /next_object request's layout when it is not known: no poses."""
    return PoseArray(StdHeader(Time(0, 0), ""), [])


@dataclass
class Order(IdlStruct, typename="packing_msgs::msg::dds_::Order_"):
    stamp: Time
    order_id: str
    items: sequence[str]
    layout: PoseArray


@dataclass
class OrderStatus(IdlStruct, typename="packing_msgs::msg::dds_::OrderStatus_"):
    stamp: Time
    order_id: str
    state: uint8
    reason: str
    reason_code: uint8


@dataclass
class PackingSequence(IdlStruct, typename="packing_msgs::msg::dds_::PackingSequence_"):
    stamp: Time
    order_id: str
    method: str
    objects: sequence[str]
    scores: sequence[float64]


STATES = {1: "ACCEPTED", 2: "REJECTED", 3: "PLANNED", 4: "EXECUTING", 5: "DONE", 6: "FAILED"}

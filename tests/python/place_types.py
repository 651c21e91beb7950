"""The /next_object and /place_object services as Cyclone DDS (Python) sees them under the
rmw_cyclonedds mapping (the nodes' `service_mapping:=cyclone`): requests on
`rq/<service>Request`, responses on `rr/<service>Reply`, each sample led by a header of the
client GUID's last 8 bytes and the request's sequence number; plain CDR, fields in the order of
the .srv files."""
from dataclasses import dataclass

from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, float64, int32, sequence, uint8, uint32

from packing_types import Point, Pose, PoseArray, Quaternion  # noqa: F401 (used by importers)


@dataclass
class Header(IdlStruct, typename="packing_cell_test::CycloneHeader"):
    guid_second_half: array[uint8, 8]
    sequence_number_high: int32
    sequence_number_low: uint32


@dataclass
class NextObjectRequest(IdlStruct, typename="packing_msgs::srv::dds_::NextObject_Request_"):
    header: Header
    order_id: str
    placed: sequence[str]
    layout: PoseArray


@dataclass
class NextObjectResponse(IdlStruct, typename="packing_msgs::srv::dds_::NextObject_Response_"):
    header: Header
    ok: bool
    error: str
    object: str
    done: bool
    remaining: sequence[str]


@dataclass
class PlaceObjectRequest(IdlStruct, typename="packing_msgs::srv::dds_::PlaceObject_Request_"):
    header: Header
    object: str
    pose: Pose
    frame: str
    contents: sequence[str]
    content_poses: sequence[Pose]
    to_come: sequence[str]
    to_come_poses: sequence[Pose]
    avoid: sequence[Pose]
    max_above_rim: float64
    drop_tests: int32
    quick: bool
    deadline: float64
    shapes: str


@dataclass
class PlaceObjectResponse(IdlStruct, typename="packing_msgs::srv::dds_::PlaceObject_Response_"):
    header: Header
    ok: bool
    error: str
    result: uint8
    reason: str
    release_pose: Pose
    settled_pose: Pose
    resting: Quaternion
    yaw: float64
    regrasp: bool
    face_up: str
    grasp: Pose
    finger_opening: float64
    approach: sequence[Pose]
    carry_bottom: float64
    top_above_rim: float64
    below_rim: bool
    drop_tested: bool
    drop_moved: float64
    drop_tilt: float64
    fragile_peak_share: float64
    displaces: sequence[uint32]

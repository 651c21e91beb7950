"""Reads an execution bag (`launch_scripts/cell.sh --record DIR`) with PyPI rosbags, types
registered from the bag's own ros2msg schemas over the ROS 2 Jazzy store, and prints a JSON
summary: per topic its type, message count and a few fields of the last message, and the URDF.

  read_execution_bag.py BAG_DIR
"""
import json
import sys
from pathlib import Path

from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore


def view(msgtype, m):
    name = msgtype.split('/')[-1]
    if name == 'TFMessage':
        return {'frames': [t.child_frame_id for t in m.transforms]}
    if name == 'JointState':
        return {'names': list(m.name)}
    if name == 'MarkerArray':
        return {'markers': [{'ns': k.ns, 'id': k.id, 'frame': k.header.frame_id,
                             'action': k.action, 'text': k.text} for k in m.markers]}
    if name == 'String':
        return {'length': len(m.data)}
    if name in ('OrderStatus', 'PackingSequence', 'PlacementResult', 'Order'):
        return {'order_id': m.order_id}
    return {}


def main(path):
    store = get_typestore(Stores.ROS2_JAZZY)
    summary = {'topics': {}}
    with Reader(Path(path)) as reader:
        types = {}
        for c in reader.connections:
            types.update(get_types_from_msg(c.msgdef.data, c.msgtype))
        store.register(types)
        for c, _, raw in reader.messages():
            m = store.deserialize_cdr(raw, c.msgtype)
            entry = summary['topics'].setdefault(c.topic, {'type': c.msgtype, 'count': 0})
            entry['count'] += 1
            entry['last'] = view(c.msgtype, m)
            if c.msgtype == 'std_msgs/msg/String' and c.topic.endswith('robot_description'):
                summary['urdf'] = m.data
    print(json.dumps(summary))


if __name__ == '__main__':
    main(sys.argv[1])

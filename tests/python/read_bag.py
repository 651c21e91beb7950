"""Reads rosbag2 (MCAP) bags with readers no one in this project wrote, and prints every message
as one tab-separated line: `reader<TAB>topic<TAB>field...` (floats as Python repr, exact).

  read_bag.py rosbags BAG_DIR...   PyPI rosbags: the rosbag2 reader (metadata.yaml + storage),
                                   types registered from the bag's own ros2msg schemas
  read_bag.py mcap FILE.mcap...    PyPI mcap + mcap-ros2-support, reading linearly (works on a
                                   file a killed writer left without summary); a torn end is
                                   reported on stderr and the messages before it are printed
"""
import sys


def pose(p):
    return [p.position.x, p.position.y, p.position.z,
            p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w]


def stamp(h):
    return [h.stamp.sec * 1_000_000_000 + h.stamp.nanosec, h.frame_id]


def row(msgtype, m):
    name = msgtype.split('/')[-1]
    if name == 'PoseStamped':
        return stamp(m.header) + pose(m.pose)
    if name == 'Bool':
        return [int(m.data)]
    if name == 'DemoEvent':
        return stamp(m.header) + [m.scene_id, m.object, m.instance, m.id, m.index] + pose(m.pose) + pose(m.grasp)
    if name == 'DemoScene':
        objects = ';'.join(f'{o.name}|{o.instance}|{o.raw_id}|' + '|'.join(repr(v) for v in pose(o.pose))
                           for o in m.objects)
        return stamp(m.header) + [m.scene_id, m.participant, ','.join(m.topics),
                                  ','.join(str(c) for c in m.counts), objects]
    return [repr(m)]


def emit(reader, topic, msgtype, m):
    fields = [repr(v) if isinstance(v, float) else str(v) for v in row(msgtype, m)]
    print('\t'.join([reader, topic] + fields))


def with_rosbags(paths):
    from pathlib import Path
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    for path in paths:
        store = get_typestore(Stores.ROS2_HUMBLE)
        with Reader(Path(path)) as reader:
            types = {}
            for c in reader.connections:
                types.update(get_types_from_msg(c.msgdef.data, c.msgtype))
            store.register(types)
            for c, _, raw in reader.messages():  # file order, as written
                emit('rosbags', c.topic, c.msgtype, store.deserialize_cdr(raw, c.msgtype))


def with_mcap(paths):
    from mcap.reader import NonSeekingReader
    from mcap_ros2.decoder import DecoderFactory
    for path in paths:
        with open(path, 'rb') as f:
            reader = NonSeekingReader(f, decoder_factories=[DecoderFactory()])
            try:
                for schema, channel, _, m in reader.iter_decoded_messages(log_time_order=False):
                    emit('mcap', channel.topic, schema.name, m)
            except Exception as e:  # a torn end after a crash: say so, keep what came before
                print(f'{path}: stopped at {type(e).__name__}: {e}', file=sys.stderr)


if __name__ == '__main__':
    kind, paths = sys.argv[1], sys.argv[2:]
    {'rosbags': with_rosbags, 'mcap': with_mcap}[kind](paths)

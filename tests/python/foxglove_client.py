"""A Foxglove WebSocket client (PyPI websockets + mcap-ros2-support), as the Foxglove app talks
to the cell's `viz` node: offers subprotocol foxglove.sdk.v1, reads the advertised channels with
their ros2msg schemas, subscribes, and decodes the CDR messages with mcap_ros2's own ros2msg
parser (not this project's types).

  foxglove_client.py URL OUT.json [--topic T]... [--until-state N] [--timeout S] [--late]

Waits until every --topic is advertised, subscribes to them, says `subscribed` on stderr, and
receives until 3 s after an /order_status with state N (or --timeout). Writes a JSON summary: the channels, per topic the count, the
first and last decoded message (a few fields), the latency of each message (now - its log time,
ns, the bridge stamps it with the time it came in from DDS), and the URDF if /robot_description
was subscribed. --late: subscribe, take what comes in 2 s (latched replay), stop.
"""
import argparse
import asyncio
import json
import signal
import struct
import sys
import time

import websockets
from mcap_ros2._dynamic import generate_dynamic


def summary(topic, m):
    """A few fields of a decoded message, enough for the test to check what it is."""
    kind = type(m).__name__
    if topic.endswith('/joint_states'):
        return {'names': list(m.name), 'positions': list(m.position),
                'stamp': [m.header.stamp.sec, m.header.stamp.nanosec]}
    if topic.endswith('/tf'):
        return {'frames': [t.child_frame_id for t in m.transforms],
                'parents': sorted({t.header.frame_id for t in m.transforms}),
                'translations': {t.child_frame_id: [t.transform.translation.x,
                                                    t.transform.translation.y,
                                                    t.transform.translation.z]
                                 for t in m.transforms}}
    if topic.endswith('/cell_markers'):
        return {'markers': [{'ns': k.ns, 'id': k.id, 'type': k.type, 'action': k.action,
                             'frame': k.header.frame_id, 'frame_locked': bool(k.frame_locked),
                             'text': k.text,
                             'scale': [k.scale.x, k.scale.y, k.scale.z],
                             'color': [k.color.r, k.color.g, k.color.b, k.color.a]}
                            for k in m.markers]}
    if topic.endswith('/robot_description'):
        return {'length': len(m.data)}
    if topic.endswith('/order_status'):
        return {'order_id': m.order_id, 'state': m.state, 'reason': m.reason}
    if topic.endswith('/packing_sequence'):
        return {'order_id': m.order_id, 'objects': list(m.objects)}
    if topic.endswith('/placements'):
        return {'order_id': m.order_id, 'object': m.object, 'in_box': bool(m.in_box)}
    if topic.endswith('/clock'):
        return {'clock': [m.clock.sec, m.clock.nanosec]}
    return {'type': kind}


RESULT = {'channels': {}, 'topics': {}, 'subprotocol': None, 'server': None}


async def run(args):
    result = RESULT
    deadline = time.monotonic() + args.timeout
    async with websockets.connect(args.url, subprotocols=['foxglove.sdk.v1'],
                                  max_size=None, ping_interval=None) as ws:
        result['subprotocol'] = ws.subprotocol
        channels = {}
        decoders = {}
        subscriptions = {}

        async def next_message():
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError
            return await asyncio.wait_for(ws.recv(), left)

        # Advertisements until every wanted topic is there.
        while not all(t in {c['topic'] for c in channels.values()} for t in args.topic):
            message = await next_message()
            if isinstance(message, bytes):
                continue
            op = json.loads(message)
            if op.get('op') == 'serverInfo':
                result['server'] = {'name': op.get('name'), 'capabilities': op.get('capabilities')}
            elif op.get('op') == 'advertise':
                for c in op['channels']:
                    channels[c['id']] = c
                    result['channels'][c['topic']] = {
                        'encoding': c['encoding'], 'schemaName': c['schemaName'],
                        'schemaEncoding': c.get('schemaEncoding'), 'schemaLength': len(c['schema'])}
        wanted = [c for c in channels.values() if c['topic'] in args.topic]
        for i, c in enumerate(wanted, start=1):
            subscriptions[i] = c
            decoders[i] = generate_dynamic(c['schemaName'], c['schema'])[c['schemaName']]
            result['topics'][c['topic']] = {'count': 0, 'first': None, 'last': None,
                                            'latency_ns': [], 'errors': []}
        await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
            {'id': i, 'channelId': c['id']} for i, c in subscriptions.items()]}))
        print('subscribed', file=sys.stderr, flush=True)

        ended_at = None
        if args.late:
            deadline = min(deadline, time.monotonic() + 2.0)
        try:
            while True:
                message = await next_message()
                if not isinstance(message, bytes):
                    continue
                received = time.time_ns()
                if message[0] != 1:  # 1: message data
                    continue
                sub, log_time = struct.unpack_from('<IQ', message, 1)
                payload = message[13:]
                c = subscriptions.get(sub)
                if c is None:
                    continue
                entry = result['topics'][c['topic']]
                entry['count'] += 1
                entry['latency_ns'].append(received - log_time)
                # Every message of the slow topics is decoded; of the 50 Hz ones (simulated time,
                # many times faster than real time) the first and every 50th, so the client
                # keeps up and the latencies are the bridge's, not a Python backlog's.
                busy = c['topic'].endswith(('/tf', '/joint_states', '/clock'))
                if busy and entry['count'] > 1 and entry['count'] % 50:
                    continue
                try:
                    decoded = decoders[sub](payload)
                except Exception as e:  # the test shows what failed to decode
                    entry['errors'].append(repr(e))
                    continue
                view = summary(c['topic'], decoded)
                if entry['first'] is None:
                    entry['first'] = view
                entry['last'] = view
                if c['topic'].endswith('/cell_markers'):
                    texts = [k['text'] for k in view['markers'] if k['text']]
                    entry.setdefault('texts', []).extend(texts)
                if c['topic'].endswith('/robot_description'):
                    result['urdf'] = decoded.data
                if c['topic'].endswith('/order_status') and decoded.state == args.until_state \
                        and ended_at is None:
                    # What follows the end (placements, the last markers) comes within 3 s.
                    ended_at = time.monotonic()
                    deadline = min(deadline, ended_at + 3.0)
        except TimeoutError:
            result['timed_out'] = ended_at is None and not args.late
    return result


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('url')
    parser.add_argument('out')
    parser.add_argument('--topic', action='append', default=[])
    parser.add_argument('--until-state', type=int, default=5)
    parser.add_argument('--timeout', type=float, default=240)
    parser.add_argument('--late', action='store_true')
    args = parser.parse_args()

    def stop(*_):
        raise KeyboardInterrupt
    # SIGTERM (a measurement script stopping the client) still writes what was received.
    signal.signal(signal.SIGTERM, stop)
    try:
        asyncio.run(run(args))
    except KeyboardInterrupt:
        RESULT['interrupted'] = True
    with open(args.out, 'w') as f:
        json.dump(RESULT, f)
    print('done', file=sys.stderr, flush=True)


if __name__ == '__main__':
    main()
